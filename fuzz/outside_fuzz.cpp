// libFuzzer target: the hand-written parsers of outside renderers' images (io/outside_image.h,
// `dvrx judge`). An input that starts with the .npy magic ("\x93NUMPY") is read as `input.npy`,
// any other as `input.pfm`. Each is read twice: as it is, and over a background (so that RGB and
// grey files are decoded too). An image that is accepted must hold width × height finite values
// per plane with alpha in [0, 1].

#include <cmath>
#include <cstdlib>

#include "core/error.h"
#include "fuzz/fuzz_support.h"
#include "io/outside_image.h"

namespace {

void check(const dvrx::OutsideImage& img) {
    if (img.width < 1 || img.height < 1 || img.fileChannels < 1 || img.fileChannels > 4)
        std::abort();
    const size_t n = size_t(img.width) * size_t(img.height);
    if (int64_t(n) > dvrx::fuzz::smallLimits().maxPixels)
        std::abort();
    for (int c = 0; c < 4; ++c) {
        if (img.rgba[size_t(c)].size() != n)
            std::abort();
        for (float v : img.rgba[size_t(c)])
            if (!std::isfinite(v) || (c == 3 && !(v >= 0.0f && v <= 1.0f)))
                std::abort();
    }
}

void read(const std::filesystem::path& p, bool background) {
    dvrx::OutsideImageOptions o;
    o.maxPixels = dvrx::fuzz::smallLimits().maxPixels;
    if (background)
        o.background = std::array<double, 3>{0.25, 0.5, 1.0};
    try {
        check(dvrx::readOutsideImage(p, o));
    } catch (const dvrx::InputError&) {
    }
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view input = dvrx::fuzz::asText(data, size);
    const bool npy = input.substr(0, 6) == "\x93NUMPY";
    const std::filesystem::path p = dvrx::fuzz::scratchDir() / (npy ? "input.npy" : "input.pfm");
    dvrx::fuzz::writeFile(p, input);
    read(p, false);
    read(p, true);
    return 0;
}
