#include "core/render_image.h"

#include <string>

#include "core/algorithm.h"

namespace dvrx {

RenderImageWriter::RenderImageWriter(LayeredImage& image, const MetricSet& metrics,
                                     std::vector<double>* exact)
    : m_width(image.width()), m_metrics(metrics.list()) {
    for (const std::string& name : renderChannelNames(metrics))
        m_channels.push_back(image.addChannel(name).data());
    if (exact) {
        exact->assign(2 * image.pixelCount(), 0.0);
        m_exact = exact->data();
    }
}

} // namespace dvrx
