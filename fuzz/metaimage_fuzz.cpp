// libFuzzer target: the input is a MetaImage .mha file (dvrx's own header parser, LOCAL, text,
// zlib and separate-data-file payloads).

#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    dvrx::fuzz::loadVolumeBytes("input.mha", dvrx::fuzz::asText(data, size));
    return 0;
}
