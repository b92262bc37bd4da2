// libFuzzer target: the input is a NIfTI-1 file, named .nii.gz when it starts with the gzip
// magic (niftilib decides by the name) and .nii otherwise.

#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const bool gzip = size >= 2 && data[0] == 0x1f && data[1] == 0x8b;
    dvrx::fuzz::loadVolumeBytes(gzip ? "input.nii.gz" : "input.nii",
                                dvrx::fuzz::asText(data, size));
    return 0;
}
