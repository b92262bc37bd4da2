#include "core/supersample.h"

#include <chrono>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/render_harness.h"

namespace dvrx {

RenderResult renderSupersampled(const RenderFunction& render, const Volume& volume,
                                const Camera& camera, const RenderOptions& options) {
    const int n = options.spp;
    if (n <= 1)
        return render(volume, camera, options);
    DVRX_CHECK(n <= kMaxSpp);
    const auto start = std::chrono::steady_clock::now();
    RenderOptions primaryOptions = options;
    primaryOptions.spp = 1;
    RenderResult out = render(volume, camera, primaryOptions);

    // The sub-pixel renders: colour only, no segment stream; their colour summed in float64.
    RenderOptions sub = primaryOptions;
    sub.metrics = MetricSet::none();
    sub.segmentVisitor = nullptr;
    sub.progress = nullptr;
    const char* rgba[4] = {"R", "G", "B", "A"};
    const size_t pixels = out.image.pixelCount();
    std::vector<double> sum(4 * pixels, 0.0);
    auto add = [&](const LayeredImage& img) {
        for (int c = 0; c < 4; ++c) {
            const std::vector<float>& v = img.channel(rgba[c]);
            for (size_t i = 0; i < pixels; ++i)
                sum[size_t(c) * pixels + i] += double(v[i]);
        }
    };
    const int centre = n % 2 == 1 ? n / 2 : -1;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            if (i == centre && j == centre) {
                add(out.image); // the primary render is this stratum
                continue;
            }
            throwIfCancelled(options);
            add(render(volume, camera.withPixelOffset(sppOffset(i, n), sppOffset(j, n)), sub)
                    .image);
        }
    const double inv = 1.0 / (double(n) * double(n));
    for (int c = 0; c < 4; ++c) {
        std::vector<float>& v = *out.image.find(rgba[c]);
        for (size_t i = 0; i < pixels; ++i)
            v[i] = float(sum[size_t(c) * pixels + i] * inv);
    }
    out.stats["spp"] = double(n);
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return out;
}

} // namespace dvrx
