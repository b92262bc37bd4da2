#pragma once
/// \file render_image.h
/// The image every renderer returns in RenderResult::image: R, G, B, A, then one channel per
/// requested metric in renderChannelNames order (row y = 0 on top, index y·W + x). One writer
/// for ray-exact, the ray caster and the cell projector, so that all of them lay out and
/// round their output the same way.

#include <cstddef>
#include <vector>

#include "core/layered_image.h"
#include "core/metrics.h"
#include "core/segment.h"

namespace dvrx {

/// Adds the render channels to an image and stores pixels into them. store() may be called
/// concurrently for different pixels.
class RenderImageWriter {
public:
    /// Adds R, G, B, A and the channels of `metrics` to `image` (already sized; channels of those
    /// names that exist are reused). The image owns the channels and must outlive the writer.
    /// `exact` (may be null): 2 doubles a pixel, A and luminance(C), written beside the image
    /// (RenderOptions::exactAlphaOut; resized here).
    RenderImageWriter(LayeredImage& image, const MetricSet& metrics,
                      std::vector<double>* exact = nullptr);

    /// Colour (premultiplied), opacity and the requested metrics of pixel (x, y), as float32.
    void store(int x, int y, const Rgba& rgba, const PixelMetrics& metrics) const {
        const size_t idx = size_t(y) * size_t(m_width) + size_t(x);
        m_channels[0][idx] = float(rgba.color.r);
        m_channels[1][idx] = float(rgba.color.g);
        m_channels[2][idx] = float(rgba.color.b);
        m_channels[3][idx] = float(rgba.alpha);
        for (size_t m = 0; m < m_metrics.size(); ++m)
            m_channels[4 + m][idx] = float(metrics[m_metrics[m]]);
        if (m_exact) {
            m_exact[2 * idx] = rgba.alpha;
            m_exact[2 * idx + 1] = luminance(rgba.color);
        }
    }

private:
    int m_width = 0;
    std::vector<Metric> m_metrics;  ///< the metric of channel 4 + i
    std::vector<float*> m_channels; ///< into the image's channels (stable: LayeredImage)
    double* m_exact = nullptr;      ///< A, I per pixel (RenderOptions::exactAlphaOut) or null
};

} // namespace dvrx
