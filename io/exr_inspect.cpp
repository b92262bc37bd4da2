#include "io/exr_inspect.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>

#include <ImfBoxAttribute.h>
#include <ImfChannelList.h>
#include <ImfChannelListAttribute.h>
#include <ImfCompressionAttribute.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFloatVectorAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputPart.h>
#include <ImfIntAttribute.h>
#include <ImfLineOrderAttribute.h>
#include <ImfMatrixAttribute.h>
#include <ImfMultiPartInputFile.h>
#include <ImfPartType.h>
#include <ImfRationalAttribute.h>
#include <ImfStringAttribute.h>
#include <ImfStringVectorAttribute.h>
#include <ImfTileDescriptionAttribute.h>
#include <ImfVecAttribute.h>

#include "core/error.h"
#include "io/exr_names.h"

namespace dvrx {

namespace {

constexpr double kInspectNaN = std::numeric_limits<double>::quiet_NaN();

/// Shortest text that reads back to the same value.
template <typename T> std::string shortestText(T value) {
    char buffer[64];
    const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
    return std::string(buffer, result.ptr);
}

const char* pixelTypeName(Imf::PixelType t) {
    switch (t) {
    case Imf::UINT:
        return "uint";
    case Imf::HALF:
        return "half";
    case Imf::FLOAT:
        return "float";
    default:
        return "unknown";
    }
}

const char* compressionName(Imf::Compression c) {
    static const char* const kNames[] = {"none",  "rle", "zips", "zip",  "piz",
                                         "pxr24", "b44", "b44a", "dwaa", "dwab"};
    const int i = int(c);
    return i >= 0 && i < int(std::size(kNames)) ? kNames[i] : "unknown";
}

const char* lineOrderName(Imf::LineOrder o) {
    switch (o) {
    case Imf::INCREASING_Y:
        return "increasing y";
    case Imf::DECREASING_Y:
        return "decreasing y";
    case Imf::RANDOM_Y:
        return "random y";
    default:
        return "unknown";
    }
}

template <class V> std::string attrVecText(const V& v, int n) {
    std::string s = "(";
    for (int i = 0; i < n; ++i)
        s += (i ? ", " : "") + shortestText(v[i]);
    return s + ")";
}

template <class M> std::string attrMatrixText(const M& m, int n) {
    std::string s = "[";
    for (int r = 0; r < n; ++r) {
        s += r ? ", [" : "[";
        for (int c = 0; c < n; ++c)
            s += (c ? ", " : "") + shortestText(m[r][c]);
        s += "]";
    }
    return s + "]";
}

/// The value of an attribute as text: strings in full, the simple types written out, "" for
/// types whose name says enough (preview images, opaque attributes, ...).
std::string attributeText(const Imf::Attribute& a) {
    if (auto* s = dynamic_cast<const Imf::StringAttribute*>(&a))
        return s->value();
    if (auto* v = dynamic_cast<const Imf::StringVectorAttribute*>(&a)) {
        std::string out = "[";
        for (size_t i = 0; i < v->value().size(); ++i)
            out += (i ? ", \"" : "\"") + v->value()[i] + "\"";
        return out + "]";
    }
    if (auto* i = dynamic_cast<const Imf::IntAttribute*>(&a))
        return std::to_string(i->value());
    if (auto* f = dynamic_cast<const Imf::FloatAttribute*>(&a))
        return shortestText(f->value());
    if (auto* d = dynamic_cast<const Imf::DoubleAttribute*>(&a))
        return shortestText(d->value());
    if (auto* v = dynamic_cast<const Imf::V2iAttribute*>(&a))
        return attrVecText(v->value(), 2);
    if (auto* v = dynamic_cast<const Imf::V2fAttribute*>(&a))
        return attrVecText(v->value(), 2);
    if (auto* v = dynamic_cast<const Imf::V2dAttribute*>(&a))
        return attrVecText(v->value(), 2);
    if (auto* v = dynamic_cast<const Imf::V3iAttribute*>(&a))
        return attrVecText(v->value(), 3);
    if (auto* v = dynamic_cast<const Imf::V3fAttribute*>(&a))
        return attrVecText(v->value(), 3);
    if (auto* v = dynamic_cast<const Imf::V3dAttribute*>(&a))
        return attrVecText(v->value(), 3);
    if (auto* b = dynamic_cast<const Imf::Box2iAttribute*>(&a))
        return attrVecText(b->value().min, 2) + " - " + attrVecText(b->value().max, 2);
    if (auto* b = dynamic_cast<const Imf::Box2fAttribute*>(&a))
        return attrVecText(b->value().min, 2) + " - " + attrVecText(b->value().max, 2);
    if (auto* m = dynamic_cast<const Imf::M33fAttribute*>(&a))
        return attrMatrixText(m->value(), 3);
    if (auto* m = dynamic_cast<const Imf::M44fAttribute*>(&a))
        return attrMatrixText(m->value(), 4);
    if (auto* m = dynamic_cast<const Imf::M33dAttribute*>(&a))
        return attrMatrixText(m->value(), 3);
    if (auto* m = dynamic_cast<const Imf::M44dAttribute*>(&a))
        return attrMatrixText(m->value(), 4);
    if (auto* c = dynamic_cast<const Imf::CompressionAttribute*>(&a))
        return compressionName(c->value());
    if (auto* l = dynamic_cast<const Imf::LineOrderAttribute*>(&a))
        return lineOrderName(l->value());
    if (auto* r = dynamic_cast<const Imf::RationalAttribute*>(&a))
        return std::to_string(r->value().n) + "/" + std::to_string(r->value().d);
    if (auto* c = dynamic_cast<const Imf::ChannelListAttribute*>(&a)) {
        int n = 0;
        for (auto it = c->value().begin(); it != c->value().end(); ++it)
            ++n;
        return std::to_string(n) + " channels";
    }
    if (auto* t = dynamic_cast<const Imf::TileDescriptionAttribute*>(&a))
        return std::to_string(t->value().xSize) + "x" + std::to_string(t->value().ySize) + " tiles";
    if (auto* v = dynamic_cast<const Imf::FloatVectorAttribute*>(&a)) {
        std::string out = "[";
        for (size_t i = 0; i < v->value().size(); ++i)
            out += (i ? ", " : "") + shortestText(v->value()[i]);
        return out + "]";
    }
    return "";
}

ExrWindow exrWindow(const Imath::Box2i& b) {
    return {b.min.x, b.min.y, b.max.x, b.max.y};
}

std::string exrWindowText(const ExrWindow& w) {
    return "(" + std::to_string(w.minX) + "," + std::to_string(w.minY) + ")-(" +
           std::to_string(w.maxX) + "," + std::to_string(w.maxY) + ")";
}

bool isDeepPart(const std::string& type) {
    return type == Imf::DEEPSCANLINE || type == Imf::DEEPTILE;
}

/// Which stored names become which canonical names (io/exr_names.h). Only files written by
/// dvrx (a `dvrx:` attribute in the header) are renamed: another program's channel named
/// `first` or `depth.a` keeps its name.
void nameChannels(ExrPart& part) {
    const bool fromDvrx =
        std::any_of(part.attributes.begin(), part.attributes.end(),
                    [](const ExrAttribute& a) { return a.name.rfind("dvrx:", 0) == 0; });
    std::vector<std::string> stored;
    for (const ExrChannel& c : part.channels)
        stored.push_back(c.name);
    const bool comparison = isComparisonChannelSet(stored);
    std::map<std::string, std::string> taken; // canonical → stored
    for (const ExrChannel& c : part.channels)
        taken[c.name] = c.name;
    std::string renamed;
    for (ExrChannel& c : part.channels) {
        c.canonical = c.name;
        if (!fromDvrx)
            continue;
        const std::string mapped = canonicalChannelName(c.name, comparison);
        if (mapped == c.name)
            continue;
        if (taken.count(mapped)) {
            part.notes.push_back("channel " + c.name + " keeps its name: " + mapped +
                                 " is taken by another channel");
            continue;
        }
        taken[mapped] = c.name;
        c.canonical = mapped;
        part.legacyNames = true;
        renamed += (renamed.empty() ? "" : ", ") + c.name + " -> " + mapped;
    }
    if (part.legacyNames)
        part.notes.push_back("dvrx channel names from before 2026-12, shown under today's names "
                             "(SPEC §7): " +
                             renamed);
}

/// Statistics of every readable channel, read in bands of rows.
void computeStatistics(Imf::MultiPartInputFile& file, ExrPart& part, int64_t bandBytes) {
    Imf::InputPart in(file, part.index);
    const ExrWindow& dw = part.dataWindow;
    const int64_t width = dw.width();
    std::vector<ExrChannel*> readable;
    for (ExrChannel& c : part.channels)
        if (c.xSampling == 1 && c.ySampling == 1)
            readable.push_back(&c);
    if (readable.empty() || width <= 0 || dw.height() <= 0)
        return;
    // At most bandBytes of buffers (one row at least), whatever the image size.
    const int64_t bandRows =
        std::clamp<int64_t>(bandBytes / (width * int64_t(readable.size()) * 4), 1, dw.height());
    std::vector<std::vector<uint32_t>> buffers(readable.size(),
                                               std::vector<uint32_t>(size_t(width * bandRows)));
    struct Sum {
        double sum = 0, min = std::numeric_limits<double>::infinity(), max = -min;
        int64_t finite = 0;
    };
    std::vector<Sum> sums(readable.size());
    for (int64_t y0 = dw.minY; y0 <= dw.maxY; y0 += bandRows) {
        const int64_t y1 = std::min<int64_t>(dw.maxY, y0 + bandRows - 1);
        Imf::FrameBuffer frame;
        for (size_t c = 0; c < readable.size(); ++c) {
            const bool isUint = readable[c]->type == "uint";
            // The slice's base is the address of pixel (0, 0): this band's first pixel is at
            // (minX, y0), so the base lies before the buffer by that many pixels.
            char* base = reinterpret_cast<char*>(buffers[c].data()) -
                         (int64_t(dw.minX) + y0 * width) * int64_t(sizeof(uint32_t));
            frame.insert(readable[c]->name,
                         Imf::Slice(isUint ? Imf::UINT : Imf::FLOAT, base, sizeof(uint32_t),
                                    sizeof(uint32_t) * size_t(width)));
        }
        in.setFrameBuffer(frame);
        in.readPixels(int(y0), int(y1));
        const size_t n = size_t(width * (y1 - y0 + 1));
        for (size_t c = 0; c < readable.size(); ++c) {
            ExrChannel& ch = *readable[c];
            Sum& s = sums[c];
            const bool isUint = ch.type == "uint";
            for (size_t i = 0; i < n; ++i) {
                double v;
                if (isUint) {
                    v = double(buffers[c][i]);
                } else {
                    float f;
                    std::memcpy(&f, &buffers[c][i], sizeof f);
                    v = f;
                }
                if (std::isnan(v)) {
                    ++ch.nan;
                } else if (std::isinf(v)) {
                    ++ch.inf;
                } else {
                    s.sum += v;
                    s.min = std::min(s.min, v);
                    s.max = std::max(s.max, v);
                    ++s.finite;
                }
            }
            ch.samples += int64_t(n);
        }
    }
    for (size_t c = 0; c < readable.size(); ++c) {
        ExrChannel& ch = *readable[c];
        const Sum& s = sums[c];
        ch.read = true;
        ch.min = s.finite ? s.min : kInspectNaN;
        ch.max = s.finite ? s.max : kInspectNaN;
        ch.mean = s.finite ? s.sum / double(s.finite) : kInspectNaN;
    }
}

template <class Fn> auto withExrFile(const std::filesystem::path& file, Fn&& fn) {
    std::error_code ec;
    if (!std::filesystem::exists(file, ec))
        throw InputError(file.string(), "", "", "file not found");
    if (!std::filesystem::is_regular_file(file, ec))
        throw InputError(file.string(), "", "", "not a regular file");
    try {
        Imf::MultiPartInputFile mp(file.c_str());
        return fn(mp);
    } catch (const InputError&) {
        throw;
    } catch (const std::exception& e) {
        throw InputError(file.string(), "", "",
                         std::string("not a valid OpenEXR file: ") + e.what());
    }
}

ExrPart readPartHeader(const Imf::Header& h, int index) {
    ExrPart part;
    part.index = index;
    part.name = h.hasName() ? h.name() : "";
    part.type =
        h.hasType() ? h.type() : (h.hasTileDescription() ? Imf::TILEDIMAGE : Imf::SCANLINEIMAGE);
    part.dataWindow = exrWindow(h.dataWindow());
    part.displayWindow = exrWindow(h.displayWindow());
    part.compression = compressionName(h.compression());
    for (auto it = h.begin(); it != h.end(); ++it)
        part.attributes.push_back(
            {it.name(), it.attribute().typeName(), attributeText(it.attribute())});
    std::sort(part.attributes.begin(), part.attributes.end(),
              [](const ExrAttribute& a, const ExrAttribute& b) { return a.name < b.name; });
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
        ExrChannel c;
        c.name = it.name();
        c.type = pixelTypeName(it.channel().type);
        c.xSampling = it.channel().xSampling;
        c.ySampling = it.channel().ySampling;
        c.min = c.max = c.mean = kInspectNaN;
        part.channels.push_back(c);
    }
    nameChannels(part);
    std::vector<std::string> names;
    for (const ExrChannel& c : part.channels)
        names.push_back(c.canonical);
    part.layers = groupChannels(names);
    std::string subsampled;
    for (const ExrChannel& c : part.channels)
        if (c.xSampling != 1 || c.ySampling != 1)
            subsampled += (subsampled.empty() ? "" : ", ") + c.name;
    if (!subsampled.empty())
        part.notes.push_back("subsampled channels are listed without statistics: " + subsampled);
    if (isDeepPart(part.type))
        part.notes.push_back("a deep part (" + part.type +
                             "): its samples are not read, only the header is shown");
    return part;
}

const ExrPart& requirePart(const ExrInspection& info, int part) {
    if (part < 0 || part >= int(info.parts.size()))
        throw InputError(
            info.file, "--part", std::to_string(part),
            "the file has " + std::to_string(info.parts.size()) +
                (info.parts.size() == 1
                     ? " part (0)"
                     : " parts (0 ... " + std::to_string(info.parts.size() - 1) + ")"));
    const ExrPart& p = info.parts[size_t(part)];
    if (isDeepPart(p.type))
        throw InputError(info.file, "--part", std::to_string(part),
                         "part " + std::to_string(part) + " is a deep part (" + p.type +
                             "), whose samples dvrx does not read");
    return p;
}

nlohmann::json finiteOrNull(double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

} // namespace

const ExrChannel* ExrPart::findChannel(const std::string& wanted) const {
    for (const ExrChannel& c : channels)
        if (c.canonical == wanted)
            return &c;
    for (const ExrChannel& c : channels)
        if (c.name == wanted)
            return &c;
    return nullptr;
}

std::vector<ExrLayer> groupChannels(const std::vector<std::string>& names) {
    std::map<std::string, ExrLayer> layers;
    static const char* const kColour[] = {"R", "G", "B", "A"};
    for (const std::string& n : names) {
        const auto dot = n.rfind('.');
        const std::string layer = dot == std::string::npos ? "" : n.substr(0, dot);
        const std::string leaf = dot == std::string::npos ? n : n.substr(dot + 1);
        ExrLayer& l = layers[layer];
        l.name = layer;
        if (std::find(std::begin(kColour), std::end(kColour), leaf) != std::end(kColour))
            l.colour.push_back(n);
        else
            l.others.push_back(n);
    }
    std::vector<ExrLayer> out;
    for (auto& [name, l] : layers) {
        auto rank = [](const std::string& full) {
            const char leaf = full.back();
            return leaf == 'R' ? 0 : leaf == 'G' ? 1 : leaf == 'B' ? 2 : 3;
        };
        std::sort(l.colour.begin(), l.colour.end(),
                  [&](const std::string& a, const std::string& b) { return rank(a) < rank(b); });
        std::sort(l.others.begin(), l.others.end());
        out.push_back(std::move(l));
    }
    return out;
}

ExrInspection inspectExr(const std::filesystem::path& file, bool statistics, int64_t bandBytes) {
    return withExrFile(file, [&](Imf::MultiPartInputFile& mp) {
        ExrInspection info;
        info.file = file.string();
        for (int p = 0; p < mp.parts(); ++p) {
            info.parts.push_back(readPartHeader(mp.header(p), p));
            ExrPart& part = info.parts.back();
            if (statistics && !isDeepPart(part.type))
                computeStatistics(mp, part, bandBytes);
        }
        return info;
    });
}

std::vector<ExrPixelValue> readExrPixel(const std::filesystem::path& file, int partIndex, int x,
                                        int y) {
    const ExrInspection info = inspectExr(file, false);
    const ExrPart& part = requirePart(info, partIndex);
    const ExrWindow& dw = part.dataWindow;
    if (!dw.contains(x, y))
        throw InputError(info.file, "--pixel", std::to_string(x) + "," + std::to_string(y),
                         "outside the data window " + exrWindowText(dw) + " of part " +
                             std::to_string(partIndex));
    return withExrFile(file, [&](Imf::MultiPartInputFile& mp) {
        Imf::InputPart in(mp, partIndex);
        // Row y alone is read, into one row buffer per channel (subsampled channels: none).
        std::vector<ExrPixelValue> values;
        for (const ExrChannel& ch : part.channels)
            values.push_back({ch.name, ch.canonical, ch.type, kInspectNaN,
                              ch.xSampling == 1 && ch.ySampling == 1});
        Imf::FrameBuffer frame;
        const int64_t width = dw.width();
        std::vector<std::vector<uint32_t>> rows(part.channels.size());
        for (size_t c = 0; c < part.channels.size(); ++c) {
            const ExrChannel& ch = part.channels[c];
            if (!values[c].sampled)
                continue;
            rows[c].assign(size_t(width), 0);
            char* base = reinterpret_cast<char*>(rows[c].data()) -
                         (int64_t(dw.minX) + int64_t(y) * width) * int64_t(sizeof(uint32_t));
            frame.insert(ch.name, Imf::Slice(ch.type == "uint" ? Imf::UINT : Imf::FLOAT, base,
                                             sizeof(uint32_t), sizeof(uint32_t) * size_t(width)));
        }
        in.setFrameBuffer(frame);
        in.readPixels(y, y);
        for (size_t c = 0; c < part.channels.size(); ++c) {
            if (!values[c].sampled)
                continue;
            const uint32_t bits = rows[c][size_t(x - dw.minX)];
            if (part.channels[c].type == "uint") {
                values[c].value = double(bits);
            } else {
                float f;
                std::memcpy(&f, &bits, sizeof f);
                values[c].value = f;
            }
        }
        return values;
    });
}

ExrSelection selectExrLayer(const ExrPart& part, const std::string& layer) {
    ExrSelection s;
    if (const ExrChannel* c = part.findChannel(layer)) {
        s.channels = {c};
        return s;
    }
    // A colour layer: "a" → a.R, a.G, a.B[, a.A]; the base layer is "" or "RGBA".
    const std::string name = (layer == "RGBA" || layer == "rgba") ? "" : layer;
    for (const ExrLayer& l : part.layers)
        if (l.name == name && l.colour.size() >= 3) {
            const std::string prefix = name.empty() ? "" : name + ".";
            bool rgb = true;
            for (const char* c : {"R", "G", "B"})
                rgb = rgb && part.findChannel(prefix + c);
            if (!rgb)
                break;
            s.colour = true;
            s.prefix = prefix;
            for (const char* c : {"R", "G", "B", "A"})
                if (const ExrChannel* ch = part.findChannel(prefix + c))
                    s.channels.push_back(ch);
            return s;
        }
    std::string known;
    for (const ExrLayer& l : part.layers) {
        if (l.colour.size() >= 3)
            known += (known.empty() ? "" : ", ") + (l.name.empty() ? std::string("RGBA") : l.name);
        for (const std::string& c : l.others)
            known += (known.empty() ? "" : ", ") + c;
    }
    throw InputError("", "--layer", layer,
                     "no such channel or colour layer in part " + std::to_string(part.index) +
                         "; there are: " + known);
}

LayeredImage readExrChannels(const std::filesystem::path& file, const ExrPart& part,
                             const std::vector<const ExrChannel*>& channels, int64_t maxPixels) {
    const ExrWindow& dw = part.dataWindow;
    const int64_t width = dw.width(), height = dw.height();
    if (width <= 0 || height <= 0 || width > (1 << 24) || height > (1 << 24) ||
        width * height > maxPixels)
        throw InputError(file.string(), "dataWindow", exrWindowText(dw),
                         "an image of " + std::to_string(width) + "x" + std::to_string(height) +
                             " pixels is more than the limit of " + std::to_string(maxPixels) +
                             " (--max-pixels)");
    if (isDeepPart(part.type))
        throw InputError(file.string(), "--part", std::to_string(part.index),
                         "a deep part, whose samples dvrx does not read");
    for (const ExrChannel* c : channels)
        if (c->xSampling != 1 || c->ySampling != 1)
            throw InputError(file.string(), "--layer", c->name,
                             "a subsampled channel (sampling " + std::to_string(c->xSampling) +
                                 "x" + std::to_string(c->ySampling) +
                                 "), which dvrx does not read");
    return withExrFile(file, [&](Imf::MultiPartInputFile& mp) {
        Imf::InputPart in(mp, part.index);
        LayeredImage image{int(width), int(height)};
        std::vector<std::vector<uint32_t>> uints;
        for (const ExrChannel* c : channels)
            image.addChannel(c->canonical);
        Imf::FrameBuffer frame;
        uints.reserve(channels.size());
        for (const ExrChannel* c : channels) {
            const bool isUint = c->type == "uint";
            uints.emplace_back(isUint ? size_t(width * height) : 0);
            char* data = isUint ? reinterpret_cast<char*>(uints.back().data())
                                : reinterpret_cast<char*>(image.find(c->canonical)->data());
            char* base =
                data - (int64_t(dw.minX) + int64_t(dw.minY) * width) * int64_t(sizeof(float));
            frame.insert(c->name, Imf::Slice(isUint ? Imf::UINT : Imf::FLOAT, base, sizeof(float),
                                             sizeof(float) * size_t(width)));
        }
        in.setFrameBuffer(frame);
        in.readPixels(dw.minY, dw.maxY);
        for (size_t i = 0; i < channels.size(); ++i)
            if (channels[i]->type == "uint") {
                std::vector<float>& out = *image.find(channels[i]->canonical);
                for (size_t p = 0; p < out.size(); ++p)
                    out[p] = float(uints[i][p]);
            }
        return image;
    });
}

nlohmann::json toJson(const ExrInspection& info) {
    nlohmann::json parts = nlohmann::json::array();
    for (const ExrPart& p : info.parts) {
        auto win = [](const ExrWindow& w) {
            return nlohmann::json{w.minX, w.minY, w.maxX, w.maxY};
        };
        nlohmann::json channels = nlohmann::json::array();
        for (const ExrChannel& c : p.channels) {
            nlohmann::json j = {{"name", c.canonical},
                                {"type", c.type},
                                {"sampling", {c.xSampling, c.ySampling}},
                                {"read", c.read},
                                {"samples", c.samples},
                                {"min", finiteOrNull(c.min)},
                                {"max", finiteOrNull(c.max)},
                                {"mean", finiteOrNull(c.mean)},
                                {"nan", c.nan},
                                {"inf", c.inf}};
            if (c.canonical != c.name)
                j["stored_as"] = c.name;
            channels.push_back(j);
        }
        nlohmann::json layers = nlohmann::json::array();
        for (const ExrLayer& l : p.layers)
            layers.push_back({{"name", l.name}, {"colour", l.colour}, {"channels", l.others}});
        nlohmann::json attributes = nlohmann::json::array();
        for (const ExrAttribute& a : p.attributes)
            attributes.push_back({{"name", a.name}, {"type", a.type}, {"value", a.value}});
        parts.push_back({{"index", p.index},
                         {"name", p.name},
                         {"type", p.type},
                         {"data_window", win(p.dataWindow)},
                         {"display_window", win(p.displayWindow)},
                         {"compression", p.compression},
                         {"channels", channels},
                         {"layers", layers},
                         {"attributes", attributes},
                         {"legacy_names", p.legacyNames},
                         {"notes", p.notes}});
    }
    return {{"file", info.file}, {"parts", parts}};
}

} // namespace dvrx
