// VTK legacy files (.vtk) with a STRUCTURED_POINTS dataset and one SCALARS array of point data,
// ASCII or BINARY (binary is big-endian, as the legacy format defines).

#include <cmath>
#include <map>

#include "core/error.h"
#include "io/format_common.h"

namespace dvrx::io {

namespace fs = std::filesystem;

namespace {

std::optional<SampleType> fromVtkType(const std::string& lower) {
    static const std::map<std::string, SampleType> kVtkTypes = {
        {"unsigned_char", SampleType::UInt8},   {"char", SampleType::Int8},
        {"unsigned_short", SampleType::UInt16}, {"short", SampleType::Int16},
        {"unsigned_int", SampleType::UInt32},   {"int", SampleType::Int32},
        {"float", SampleType::Float32},         {"double", SampleType::Float64},
    };
    auto it = kVtkTypes.find(lower);
    return it == kVtkTypes.end() ? std::nullopt : std::optional<SampleType>(it->second);
}

/// Lines of the header text with their byte offsets, so the data start is known exactly.
class LineCursor {
public:
    LineCursor(const std::string& text, bool wholeFile, std::string file)
        : m_text(text), m_wholeFile(wholeFile), m_file(std::move(file)) {}

    bool atEnd() const { return m_pos >= m_text.size(); }
    size_t pos() const { return m_pos; }

    /// The next line without its end-of-line characters.
    std::string_view next() {
        size_t eol = m_text.find('\n', m_pos);
        if (eol == std::string::npos) {
            if (!m_wholeFile)
                fail({m_file, "", ""}, "the header is longer than 1 MiB: not a VTK legacy file?");
            eol = m_text.size();
        }
        std::string_view line = std::string_view(m_text).substr(m_pos, eol - m_pos);
        m_pos = std::min(eol + 1, m_text.size());
        if (!line.empty() && line.back() == '\r')
            line.remove_suffix(1);
        return line;
    }

private:
    const std::string& m_text;
    bool m_wholeFile;
    std::string m_file;
    size_t m_pos = 0;
};

glm::dvec3 parseVec3(const std::vector<std::string>& words, const std::string& file,
                     const std::string& line) {
    if (words.size() != 4)
        fail({file, words[0], line}, "expected 3 numbers after " + words[0]);
    glm::dvec3 v;
    for (int a = 0; a < 3; ++a)
        if (!parseDouble(words[size_t(a) + 1], v[a]))
            fail({file, words[0], line}, "'" + words[size_t(a) + 1] + "' is not a number");
    return v;
}

} // namespace

DecodedVolume readVtkVolume(const VolumeFileRequest& request) {
    const fs::path& path = request.file;
    const std::string file = path.string();
    const int64_t fileSize = regularFileSize(path, request.fieldPrefix);
    const std::string text = readFilePrefix(path, kMaxHeaderBytes);
    LineCursor cur(text, int64_t(text.size()) == fileSize, file);

    // Line 1: version, line 2: title, line 3: ASCII or BINARY.
    const std::string_view magic = cur.next();
    if (lowerCase(magic.substr(0, 14)) != "# vtk datafile")
        fail({file, "", std::string(magic.substr(0, 40))},
             "not a VTK legacy file: the first line must be '# vtk DataFile Version x.y'");
    if (cur.atEnd())
        fail({file, "", ""}, "the VTK header ends after its first line");
    cur.next();
    const std::string mode = lowerCase(trimView(cur.next()));
    if (mode != "ascii" && mode != "binary")
        fail({file, "format", mode}, "the third line must be ASCII or BINARY");
    const bool binary = mode == "binary";

    // The dataset section, then POINT_DATA and its SCALARS.
    std::optional<std::array<int64_t, 3>> dims;
    std::string dimsLine;
    std::optional<glm::dvec3> spacing, origin;
    std::string spacingLine;
    std::optional<SampleType> type;
    bool sawDataset = false;
    int64_t pointCount = -1;
    while (!type) {
        if (cur.atEnd())
            fail({file, "SCALARS", ""}, "the file ends before a SCALARS array of point data");
        const std::string line(trimView(cur.next()));
        const auto words = splitWords(line);
        if (words.empty())
            continue;
        const std::string key = lowerCase(words[0]);
        if (key == "dataset") {
            const std::string kind = words.size() > 1 ? words[1] : "";
            if (lowerCase(kind) != "structured_points")
                fail({file, "DATASET", kind},
                     "only DATASET STRUCTURED_POINTS is supported (a regular grid)");
            sawDataset = true;
        } else if (!sawDataset) {
            fail({file, words[0], line}, "expected DATASET STRUCTURED_POINTS here");
        } else if (key == "dimensions") {
            if (words.size() != 4)
                fail({file, "DIMENSIONS", line}, "expected 3 integers");
            std::array<int64_t, 3> d{};
            for (size_t a = 0; a < 3; ++a)
                if (!parseInt64(words[a + 1], d[a]))
                    fail({file, "DIMENSIONS", line}, "'" + words[a + 1] + "' is not an integer");
            dims = d;
            dimsLine = words[1] + " " + words[2] + " " + words[3];
        } else if (key == "spacing" || key == "aspect_ratio") {
            spacing = parseVec3(words, file, line);
            spacingLine = line;
        } else if (key == "origin") {
            origin = parseVec3(words, file, line);
        } else if (key == "point_data") {
            if (words.size() != 2 || !parseInt64(words[1], pointCount))
                fail({file, "POINT_DATA", line}, "expected POINT_DATA n");
        } else if (key == "cell_data") {
            fail({file, "CELL_DATA", line},
                 "cell data are not supported: dvrx needs samples at the grid points");
        } else if (key == "scalars") {
            if (pointCount < 0)
                fail({file, "SCALARS", line}, "SCALARS must follow POINT_DATA");
            if (words.size() < 3 || words.size() > 4)
                fail({file, "SCALARS", line}, "expected SCALARS name type [components]");
            type = fromVtkType(lowerCase(words[2]));
            if (!type)
                fail({file, "SCALARS", words[2]},
                     "unsupported type; supported: unsigned_char char unsigned_short short "
                     "unsigned_int int float double");
            int64_t comps = 1;
            if (words.size() == 4 && (!parseInt64(words[3], comps) || comps != 1))
                fail({file, "SCALARS", line}, "only 1 component per point is supported");
        } else {
            fail({file, words[0], line},
                 "unsupported keyword here (dvrx reads DIMENSIONS, SPACING, ORIGIN, "
                 "POINT_DATA and one SCALARS array)");
        }
    }
    if (!dims)
        fail({file, "DIMENSIONS", ""}, "the dataset has no DIMENSIONS");
    const FieldRef dimsRef{file, "DIMENSIONS", dimsLine};
    const VoxelCount count = checkedVoxelCount(*dims, sampleBytes(*type), request.limits, dimsRef);
    if (pointCount != count.voxels)
        fail({file, "POINT_DATA", std::to_string(pointCount)},
             "does not match DIMENSIONS " + dimsLine + " (" + std::to_string(count.voxels) +
                 " points)");

    // An optional LOOKUP_TABLE line; the data start right after it (or after SCALARS).
    size_t dataStart = cur.pos();
    {
        LineCursor peek = cur;
        std::string_view next;
        while (!peek.atEnd()) {
            next = trimView(peek.next());
            if (!next.empty() || binary)
                break;
        }
        if (lowerCase(next.substr(0, 12)) == "lookup_table")
            dataStart = peek.pos();
    }

    DecodedVolume out;
    out.dims = glm::ivec3(int((*dims)[0]), int((*dims)[1]), int((*dims)[2]));
    out.dimsSource = dimsRef;
    const int64_t avail = fileSize - int64_t(dataStart);
    if (binary) {
        if (avail < count.bytes)
            fail(dimsRef, sizeMismatchReason(*dims, *type, count.bytes, avail,
                                             "the binary data are too short (truncated?)"));
        const std::vector<uint8_t> bytes = readFileRange(path, int64_t(dataStart), count.bytes);
        decodeSamples(bytes.data(), count.voxels, *type, true, true, std::nullopt, file, out);
    } else {
        const std::vector<uint8_t> rest = readFileRange(path, int64_t(dataStart), avail);
        std::vector<uint8_t> samples;
        parseTextSamples(std::string_view(reinterpret_cast<const char*>(rest.data()), rest.size()),
                         count.voxels, *type, samples, {file, "data", ""});
        decodeSamples(samples.data(), count.voxels, *type, hostBigEndian(), false, std::nullopt,
                      file, out);
    }
    if (spacing) {
        out.spacing = spacing;
        out.spacingSource = {file, "SPACING", spacingLine};
    }
    out.origin = origin;
    return out;
}

} // namespace dvrx::io
