#include "core/layered_image.h"

#include <stdexcept>

#include "core/error.h"

namespace dvrx {

// ---------------------------------------------------------------------------------------------
// LayeredImage

std::vector<float>& LayeredImage::addChannel(const std::string& name, float fill) {
    if (std::vector<float>* existing = find(name))
        return *existing;
    // m_channels is a deque: references returned earlier stay valid as it grows.
    m_channels.emplace_back(name, std::vector<float>(pixelCount(), fill));
    return m_channels.back().second;
}

const std::vector<float>* LayeredImage::find(const std::string& name) const {
    for (const auto& [channelName, values] : m_channels)
        if (channelName == name)
            return &values;
    return nullptr;
}

std::vector<float>* LayeredImage::find(const std::string& name) {
    for (auto& [channelName, values] : m_channels)
        if (channelName == name)
            return &values;
    return nullptr;
}

const std::vector<float>& LayeredImage::channel(const std::string& name) const {
    if (const std::vector<float>* values = find(name))
        return *values;
    throw std::out_of_range("layered image has no channel '" + name + "'");
}

std::vector<std::string> LayeredImage::channelNames() const {
    std::vector<std::string> names;
    names.reserve(m_channels.size());
    for (const auto& entry : m_channels)
        names.push_back(entry.first);
    return names;
}

// ---------------------------------------------------------------------------------------------
// Atomic output

} // namespace dvrx
