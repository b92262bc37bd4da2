#pragma once
/// \file layered_image.h
/// A layered image: named float32 channels of one size ("R", "ncells", "a.R", "diff.A", ...)
/// and string attributes that record how it was made. io/exr.h writes and reads it as one
/// OpenEXR file (SPEC §7).

#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace dvrx {

class LayeredImage {
public:
    LayeredImage() = default;
    LayeredImage(int width, int height) : m_width(width), m_height(height) {}

    int width() const { return m_width; }
    int height() const { return m_height; }
    size_t pixelCount() const { return size_t(m_width) * size_t(m_height); }

    /// Add a channel filled with `fill` (or return the existing one of that name). The reference
    /// stays valid while the image lives, also when more channels are added.
    std::vector<float>& addChannel(const std::string& name, float fill = 0.0f);
    /// The channel of that name, or nullptr.
    const std::vector<float>* find(const std::string& name) const;
    std::vector<float>* find(const std::string& name);
    /// The channel of that name; throws std::out_of_range naming it when absent.
    const std::vector<float>& channel(const std::string& name) const;
    /// Channel names in insertion order (EXR itself stores them sorted).
    std::vector<std::string> channelNames() const;
    bool empty() const { return m_channels.empty(); }

    float at(const std::string& name, int x, int y) const {
        return channel(name)[size_t(y) * size_t(m_width) + size_t(x)];
    }

    /// Reproduction attributes (name → text), written as EXR string attributes.
    std::map<std::string, std::string>& attributes() { return m_attributes; }
    const std::map<std::string, std::string>& attributes() const { return m_attributes; }

private:
    int m_width = 0, m_height = 0;
    std::deque<std::pair<std::string, std::vector<float>>> m_channels; ///< deque: stable references
    std::map<std::string, std::string> m_attributes;
};

} // namespace dvrx
