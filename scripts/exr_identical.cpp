// exr_identical: are two OpenEXR files pixel-identical, channel by channel?
//
// Standalone tool for scripts/check-identical.sh (not part of the CMake build):
//
//   g++ -O2 -std=c++20 -I. scripts/exr_identical.cpp io/exr_names.cpp -o exr_identical
//       $(pkg-config --cflags --libs OpenEXR)   # one line, from the repository root
//   exr_identical BEFORE.exr AFTER.exr    # compare
//   exr_identical --self-test             # check the renaming rules
//
// Reads every channel of both files (FLOAT and HALF as float, UINT as uint32), maps the channel
// names of BOTH files through the legacy -> current renaming of SPEC §7 (canonicalChannelName
// below), and checks: same data window, same set of mapped names, same pixel type per channel,
// every channel bit-identical (float bit patterns are compared, so NaN == NaN when the bits
// agree, and -0 != +0). Header attributes (timings, command line, ...) are not compared.
//
// Prints one line:
//   IDENTICAL <n_channels>
//   DIFFERENT: <reason>
//   MISSING: channel X only in BEFORE[; channel Y only in AFTER ...]
//   UNREADABLE: <file>: <reason>
// Exit status: 0 identical, 1 different or missing, 2 unreadable (or bad usage).

#include <ImathBox.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfMultiPartInputFile.h>
#include <ImfPixelType.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "io/exr_names.h"

namespace {

// Legacy -> current channel names (SPEC §7; dvrx wrote the legacy form until 2026-12): the
// mapping lives in the library (io/exr_names.h, also used by `dvrx inspect`) and is compiled
// beside this file: <m>.a -> a.<m>, <m>.b -> b.<m>, <m>.diff -> diff.<m> in a comparison file,
// a bare metric name <m> -> metrics.<m> in a single render, everything else unchanged.
using dvrx::canonicalChannelName;

bool isComparisonFile(const std::vector<std::string>& names) {
    return dvrx::isComparisonChannelSet(names);
}

// ---------------------------------------------------------------------------------------------

struct Channel {
    std::string fileName; // as stored in the file
    Imf::PixelType type = Imf::FLOAT;
    std::vector<std::uint32_t> bits; // FLOAT/HALF: float bit pattern; UINT: the value
};

struct Image {
    Imath::Box2i dataWindow;
    std::map<std::string, Channel> channels; // keyed by the canonical (mapped) name
};

const char* typeName(Imf::PixelType t) {
    switch (t) {
    case Imf::UINT:
        return "uint";
    case Imf::HALF:
        return "half";
    case Imf::FLOAT:
        return "float";
    default:
        return "?";
    }
}

Image readImage(const std::string& path) {
    {
        Imf::MultiPartInputFile mp(path.c_str());
        if (mp.parts() != 1)
            throw std::runtime_error("has " + std::to_string(mp.parts()) +
                                     " parts (only single-part files are supported)");
    }
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    Image img;
    img.dataWindow = header.dataWindow();
    const long w = long(img.dataWindow.max.x) - img.dataWindow.min.x + 1;
    const long h = long(img.dataWindow.max.y) - img.dataWindow.min.y + 1;
    if (w <= 0 || h <= 0)
        throw std::runtime_error("empty data window");
    const std::size_t n = std::size_t(w) * std::size_t(h);

    std::vector<std::string> names;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it)
        names.emplace_back(it.name());
    const bool comparison = isComparisonFile(names);

    Imf::FrameBuffer fb;
    for (auto it = header.channels().begin(); it != header.channels().end(); ++it) {
        const Imf::Channel& ch = it.channel();
        if (ch.xSampling != 1 || ch.ySampling != 1)
            throw std::runtime_error(std::string("channel ") + it.name() +
                                     " is subsampled (not supported)");
        const std::string mapped = canonicalChannelName(it.name(), comparison);
        auto [slot, inserted] = img.channels.try_emplace(mapped);
        if (!inserted)
            throw std::runtime_error("channels " + slot->second.fileName + " and " + it.name() +
                                     " both map to " + mapped);
        Channel& c = slot->second;
        c.fileName = it.name();
        c.type = ch.type;
        c.bits.assign(n, 0);
        // HALF is read as FLOAT (exact); FLOAT and UINT in their own 32-bit type.
        const Imf::PixelType readAs = ch.type == Imf::UINT ? Imf::UINT : Imf::FLOAT;
        char* base = reinterpret_cast<char*>(c.bits.data()) -
                     (long(img.dataWindow.min.x) + long(img.dataWindow.min.y) * w) *
                         long(sizeof(std::uint32_t));
        fb.insert(it.name(), Imf::Slice(readAs, base, sizeof(std::uint32_t),
                                        sizeof(std::uint32_t) * std::size_t(w)));
    }
    file.setFrameBuffer(fb);
    file.readPixels(img.dataWindow.min.y, img.dataWindow.max.y);
    return img;
}

float asFloat(std::uint32_t bits) {
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

std::string boxText(const Imath::Box2i& b) {
    std::ostringstream s;
    s << "(" << b.min.x << "," << b.min.y << ")-(" << b.max.x << "," << b.max.y << ")";
    return s.str();
}

// Describes how channel `name` differs; empty when bit-identical.
std::string channelDifference(const std::string& name, const Channel& before, const Channel& after,
                              const Imath::Box2i& dw) {
    if (before.type != after.type)
        return "channel " + name + " is " + typeName(before.type) + " in BEFORE, " +
               typeName(after.type) + " in AFTER";
    const long w = long(dw.max.x) - dw.min.x + 1;
    std::size_t count = 0, nanMismatch = 0;
    double maxD = -1.0;
    std::size_t at = 0;
    for (std::size_t i = 0; i < before.bits.size(); ++i) {
        if (before.bits[i] == after.bits[i])
            continue;
        ++count;
        double d;
        if (before.type == Imf::UINT) {
            d = std::fabs(double(before.bits[i]) - double(after.bits[i]));
        } else {
            const double x = asFloat(before.bits[i]), y = asFloat(after.bits[i]);
            if (std::isnan(x) || std::isnan(y)) {
                ++nanMismatch;
                d = std::numeric_limits<double>::infinity();
            } else {
                d = std::fabs(x - y); // 0 for -0 vs +0, inf for inf vs finite
                if (std::isnan(d))
                    d = std::numeric_limits<double>::infinity();
            }
        }
        if (d > maxD) {
            maxD = d;
            at = i;
        }
    }
    if (count == 0)
        return {};
    std::ostringstream s;
    s.precision(9);
    const long x = long(at % std::size_t(w)) + dw.min.x, y = long(at / std::size_t(w)) + dw.min.y;
    s << "channel " << name;
    if (before.fileName != after.fileName)
        s << " (BEFORE " << before.fileName << ", AFTER " << after.fileName << ")";
    else if (before.fileName != name)
        s << " (stored as " << before.fileName << ")";
    s << " differs at " << count << " pixel" << (count == 1 ? "" : "s") << ", max |d| " << maxD
      << " at (" << x << "," << y << "): ";
    if (before.type == Imf::UINT)
        s << before.bits[at] << " vs " << after.bits[at];
    else
        s << asFloat(before.bits[at]) << " vs " << asFloat(after.bits[at]);
    if (nanMismatch)
        s << ", " << nanMismatch << " with NaN on one side or different NaN bits";
    return s.str();
}

// "x; y; z" with at most `cap` items, then "; ... and N more".
std::string joinCapped(const std::vector<std::string>& items, std::size_t cap) {
    std::string out;
    for (std::size_t i = 0; i < items.size() && i < cap; ++i)
        out += (i ? "; " : "") + items[i];
    if (items.size() > cap)
        out += "; ... and " + std::to_string(items.size() - cap) + " more";
    return out;
}

int compareFiles(const std::string& beforePath, const std::string& afterPath) {
    Image before, after;
    try {
        before = readImage(beforePath);
    } catch (const std::exception& e) {
        std::printf("UNREADABLE: %s: %s\n", beforePath.c_str(), e.what());
        return 2;
    }
    try {
        after = readImage(afterPath);
    } catch (const std::exception& e) {
        std::printf("UNREADABLE: %s: %s\n", afterPath.c_str(), e.what());
        return 2;
    }

    if (before.dataWindow != after.dataWindow) {
        std::printf("DIFFERENT: data window %s in BEFORE, %s in AFTER\n",
                    boxText(before.dataWindow).c_str(), boxText(after.dataWindow).c_str());
        return 1;
    }

    std::vector<std::string> missing;
    for (const auto& [name, ch] : before.channels)
        if (!after.channels.count(name))
            missing.push_back("channel " + name +
                              (ch.fileName != name ? " (" + ch.fileName + ")" : "") +
                              " only in BEFORE");
    for (const auto& [name, ch] : after.channels)
        if (!before.channels.count(name))
            missing.push_back("channel " + name +
                              (ch.fileName != name ? " (" + ch.fileName + ")" : "") +
                              " only in AFTER");
    if (!missing.empty()) {
        std::printf("MISSING: %s\n", joinCapped(missing, 16).c_str());
        return 1;
    }

    std::vector<std::string> diffs;
    for (const auto& [name, ch] : before.channels) {
        std::string d = channelDifference(name, ch, after.channels.at(name), before.dataWindow);
        if (!d.empty())
            diffs.push_back(std::move(d));
    }
    if (!diffs.empty()) {
        std::printf("DIFFERENT: %zu of %zu channels: %s\n", diffs.size(), before.channels.size(),
                    joinCapped(diffs, 8).c_str());
        return 1;
    }
    std::printf("IDENTICAL %zu\n", before.channels.size());
    return 0;
}

// ---------------------------------------------------------------------------------------------
// --self-test: the renaming rules above, checked with a few cases.
// ---------------------------------------------------------------------------------------------
int selfTest() {
    int failures = 0;
    auto expect = [&](const std::string& in, bool comparison, const std::string& want) {
        const std::string got = canonicalChannelName(in, comparison);
        const std::string again = canonicalChannelName(got, comparison);
        if (got != want || again != got) {
            std::printf("FAIL: %s (%s) -> %s, again -> %s, want %s\n", in.c_str(),
                        comparison ? "comparison" : "render", got.c_str(), again.c_str(),
                        want.c_str());
            ++failures;
        }
    };
    // Comparison files: legacy -> current.
    for (const std::string& s : dvrx::legacyMetricNames()) {
        expect(s + ".a", true, "a." + s);
        expect(s + ".b", true, "b." + s);
        expect(s + ".diff", true, "diff." + s);
        expect("a." + s, true, "a." + s); // already current
        expect("b." + s, true, "b." + s);
        expect("diff." + s, true, "diff." + s);
    }
    expect("err.a", true, "a.err");
    expect("err.b", true, "b.err");
    expect("a.err", true, "a.err");
    expect("b.err", true, "b.err");
    expect("w.a", true, "a.w"); // any prefix that is not a layer name
    // Left alone in a comparison.
    for (const char* keep :
         {"R",           "G",           "B",          "A",         "a.R",         "a.A",
          "b.G",         "diff.A",      "diff.R",     "sim.corr",  "sim.jaccard", "sim.std",
          "agree.cells", "agree.depth", "agree.rgba", "agree.tie", "a.w",         "b.w",
          "diff.w",      "a.b",         "b.a",        "diff.a",    "sim.a",       "agree.diff",
          "ncells",      "x.y",         ".a"})
        expect(keep, true, keep);
    // Single renders.
    for (const std::string& s : dvrx::legacyMetricNames()) {
        expect(s, false, "metrics." + s);
        expect("metrics." + s, false, "metrics." + s);
    }
    for (const char* keep : {"R", "G", "B", "A", "ncells.a", "foo", "metrics.other", "Z"})
        expect(keep, false, keep);
    // File classification.
    if (!isComparisonFile({"R", "a.R"}) || isComparisonFile({"R", "ncells", "b.R", "xa.R"})) {
        std::printf("FAIL: isComparisonFile\n");
        ++failures;
    }
    if (failures) {
        std::printf("self-test: %d failure(s)\n", failures);
        return 1;
    }
    std::printf("self-test: ok\n");
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    if (argc == 2 && std::string_view(argv[1]) == "--self-test")
        return selfTest();
    if (argc != 3) {
        std::fprintf(stderr,
                     "usage: %s BEFORE.exr AFTER.exr   (exit 0 identical, 1 different, 2 "
                     "unreadable)\n       %s --self-test\n",
                     argv[0], argv[0]);
        return 2;
    }
    try {
        return compareFiles(argv[1], argv[2]);
    } catch (const std::exception& e) {
        std::printf("UNREADABLE: %s\n", e.what());
        return 2;
    }
}
