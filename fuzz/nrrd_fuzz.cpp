// libFuzzer target: the input is a .nrrd file (header through teem, then dvrx's size checks and
// sample conversion). A "data file:" line may name other files; only the scratch folder is
// written, so at worst it reads a small existing file.

#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    dvrx::fuzz::loadVolumeBytes("input.nrrd", dvrx::fuzz::asText(data, size));
    return 0;
}
