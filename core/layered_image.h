#pragma once
/// \file layered_image.h
/// A layered image: named float32 channels of one size ("R", "ncells", "a.R", "diff.A", ...)
/// and string attributes that record how it was made. Written as one OpenEXR file (SPEC §7):
/// float32 channels, ZIP compression, one string attribute per entry of `attributes`.

#include <deque>
#include <filesystem>
#include <functional>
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

/// Write as a single-part scanline OpenEXR file, float32, ZIP compression. Written to a
/// temporary file in the same folder and renamed into place, so a failure leaves no partial
/// output. Throws InputError (field "-o") when the folder does not exist or is not writable.
void writeExr(const LayeredImage& image, const std::filesystem::path& path);

/// Read every channel (as float) and every string attribute of an EXR file. Throws InputError
/// naming the file when it is missing or not a valid EXR.
LayeredImage readExr(const std::filesystem::path& path);

/// Write an output file atomically: `write` is called with a temporary path in the same folder
/// as `path` (`<path>.tmp-<pid>`), which is then renamed onto `path`. If `write` throws, the
/// temporary file is removed and the exception propagates, so no partial output remains.
/// Throws InputError (field "-o", value `path`) when the folder does not exist or the rename
/// fails. Used by writeExr and the PNG writers; usable for any other output file.
void writeFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& tmp)>& write);

} // namespace dvrx
