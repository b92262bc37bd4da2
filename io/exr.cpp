#include "io/exr.h"

#include <charconv>
#include <stdexcept>
#include <system_error>
#include <unistd.h>

#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>

#include "core/error.h"

namespace dvrx {

void writeFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path& tmp)>& write) {
    namespace fs = std::filesystem;
    if (path.empty())
        throw InputError("", "-o", "", "no output file name given");
    const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(folder, ec))
        throw InputError("", "-o", path.string(),
                         "output folder '" + folder.string() + "' does not exist");
    if (fs::is_directory(path, ec))
        throw InputError("", "-o", path.string(), "output path is a folder");
    if (::access(folder.c_str(), W_OK) != 0)
        throw InputError("", "-o", path.string(),
                         "output folder '" + folder.string() + "' is not writable");

    // The temporary file sits beside the target so that the final rename stays on one file
    // system and is atomic: readers see either the old file or the complete new one.
    const fs::path tmp = path.string() + ".tmp-" + std::to_string(::getpid());
    try {
        write(tmp);
        fs::rename(tmp, path);
    } catch (const fs::filesystem_error& e) {
        fs::remove(tmp, ec);
        throw InputError("", "-o", path.string(), std::string("cannot write: ") + e.what());
    } catch (...) {
        fs::remove(tmp, ec);
        throw;
    }
}

// ---------------------------------------------------------------------------------------------
// OpenEXR

void writeExr(const LayeredImage& image, const std::filesystem::path& path) {
    if (image.width() <= 0 || image.height() <= 0)
        throw InputError("", "-o", path.string(),
                         "cannot write an empty image (" + std::to_string(image.width()) + "x" +
                             std::to_string(image.height()) + ")");
    const std::vector<std::string> names = image.channelNames();
    if (names.empty())
        throw InputError("", "-o", path.string(),
                         "the image has no channels (OpenEXR needs at least one)");
    for (const std::string& name : names)
        DVRX_CHECK_EQ(image.channel(name).size(), image.pixelCount());

    writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
        try {
            // Header: data window = display window = (0,0)-(w-1,h-1), ZIP, one FLOAT channel
            // per layer and one string attribute per reproduction entry.
            Imf::Header header(image.width(), image.height());
            header.compression() = Imf::ZIP_COMPRESSION;
            for (const std::string& name : names)
                header.channels().insert(name, Imf::Channel(Imf::FLOAT));
            for (const auto& [key, value] : image.attributes())
                header.insert(key, Imf::StringAttribute(value));

            // Frame buffer: the channels are row-major float arrays starting at pixel (0,0).
            // OpenEXR's Slice takes a non-const pointer but only reads through it when writing.
            Imf::FrameBuffer frame;
            const size_t rowBytes = sizeof(float) * size_t(image.width());
            for (const std::string& name : names) {
                char* base =
                    reinterpret_cast<char*>(const_cast<float*>(image.channel(name).data()));
                frame.insert(name, Imf::Slice(Imf::FLOAT, base, sizeof(float), rowBytes));
            }

            Imf::OutputFile file(tmp.c_str(), header);
            file.setFrameBuffer(frame);
            file.writePixels(image.height());
        } catch (const InputError&) {
            throw;
        } catch (const std::exception& e) {
            // Iex::BaseExc derives from std::exception: disk full, permission denied, a bad
            // attribute name clashing with a standard attribute type, ...
            throw InputError("", "-o", path.string(),
                             std::string("cannot write OpenEXR file: ") + e.what());
        }
    });
}

namespace {

/// Shortest text that reads back to the same value.
template <typename T> std::string numberText(T value) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    return std::string(buffer, result.ptr);
}

/// Standard attributes that are part of every header and not reproduction data.
bool isStandardAttribute(const std::string& name) {
    static const char* const kNames[] = {"channels",
                                         "compression",
                                         "dataWindow",
                                         "displayWindow",
                                         "lineOrder",
                                         "pixelAspectRatio",
                                         "screenWindowCenter",
                                         "screenWindowWidth",
                                         "type",
                                         "name",
                                         "version",
                                         "chunkCount",
                                         "tiles"};
    for (const char* standard : kNames)
        if (name == standard)
            return true;
    return false;
}

} // namespace

LayeredImage readExr(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec))
        throw InputError(path.string(), "", "", "file not found");
    if (!std::filesystem::is_regular_file(path, ec))
        throw InputError(path.string(), "", "", "not a regular file");
    try {
        Imf::InputFile file(path.c_str());
        const Imf::Header& header = file.header();
        const Imath::Box2i dataWindow = header.dataWindow();
        const long width = long(dataWindow.max.x) - long(dataWindow.min.x) + 1;
        const long height = long(dataWindow.max.y) - long(dataWindow.min.y) + 1;
        if (width <= 0 || height <= 0 || width > (1L << 24) || height > (1L << 24))
            throw InputError(path.string(), "dataWindow", "",
                             "unsupported data window " + std::to_string(width) + "x" +
                                 std::to_string(height));
        LayeredImage image{int(width), int(height)};

        // Channels: every one read as FLOAT (OpenEXR converts HALF and UINT on the fly), in
        // the file's (alphabetical) order.
        // All channels are added before any pointer is taken, so no later addChannel can
        // move a buffer the frame buffer points into.
        for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
            if (it.channel().xSampling != 1 || it.channel().ySampling != 1)
                throw InputError(path.string(), it.name(), "",
                                 "subsampled channels are not supported");
            image.addChannel(it.name());
        }
        Imf::FrameBuffer frame;
        for (const std::string& name : image.channelNames())
            frame.insert(name, Imf::Slice::Make(Imf::FLOAT, image.find(name)->data(), dataWindow,
                                                sizeof(float), sizeof(float) * size_t(width)));
        file.setFrameBuffer(frame);
        file.readPixels(dataWindow.min.y, dataWindow.max.y);

        // Attributes: strings as they are, simple numbers as text, anything else skipped.
        for (auto it = header.begin(); it != header.end(); ++it) {
            const std::string name = it.name();
            if (isStandardAttribute(name))
                continue;
            const Imf::Attribute& attribute = it.attribute();
            if (auto* s = dynamic_cast<const Imf::StringAttribute*>(&attribute))
                image.attributes()[name] = s->value();
            else if (auto* i = dynamic_cast<const Imf::IntAttribute*>(&attribute))
                image.attributes()[name] = std::to_string(i->value());
            else if (auto* f = dynamic_cast<const Imf::FloatAttribute*>(&attribute))
                image.attributes()[name] = numberText(f->value());
            else if (auto* d = dynamic_cast<const Imf::DoubleAttribute*>(&attribute))
                image.attributes()[name] = numberText(d->value());
        }
        return image;
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        throw InputError(path.string(), "", "",
                         std::string("not a valid OpenEXR file: ") + e.what());
    }
}

} // namespace dvrx
