// libFuzzer target: a raw volume with its NAME.json sidecar. The input is the sidecar's JSON
// text, one NUL byte, then the raw file's bytes (gzip when they start with its magic); without
// a NUL the whole input is the sidecar and the raw file is empty.

#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view input = dvrx::fuzz::asText(data, size);
    const size_t nul = input.find('\0');
    const std::string_view sidecar = input.substr(0, nul);
    const std::string_view raw = nul == std::string_view::npos ? "" : input.substr(nul + 1);
    dvrx::fuzz::writeFile(dvrx::fuzz::scratchDir() / "input.json", sidecar);
    dvrx::fuzz::loadVolumeBytes("input.raw", raw);
    return 0;
}
