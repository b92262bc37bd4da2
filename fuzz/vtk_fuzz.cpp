// libFuzzer target: the input is a VTK legacy .vtk file (dvrx's own parser, ASCII and BINARY).

#include "fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    dvrx::fuzz::loadVolumeBytes("input.vtk", dvrx::fuzz::asText(data, size));
    return 0;
}
