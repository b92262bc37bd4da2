// `dvrx inspect`'s library part (io/exr_inspect.h): any EXR — HALF, FLOAT and UINT channels, a
// data window away from the origin, several parts, scanline and tiled — read with statistics,
// layers grouped as viewers group them, attributes, one pixel's values, one channel or colour
// layer as an image; and dvrx's channel names before 2026-12 (io/exr_names.h). The test files
// are written with OpenEXR's own API and values whose statistics are known in closed form.

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <map>

#include <Imath/half.h>
#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfMultiPartOutputFile.h>
#include <ImfOutputPart.h>
#include <ImfPartType.h>
#include <ImfStringAttribute.h>
#include <ImfTiledOutputPart.h>
#include <ImfVecAttribute.h>

#include "core/error.h"
#include "io/exr.h"
#include "io/exr_inspect.h"
#include "io/exr_names.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using namespace dvrx;

namespace {

// Part 0: data window (10, 20)-(15, 23), 6×4 pixels; R = x/4, G = y/8, B = 0.25, A = 1 (half,
// exact); id = 1000·y + x (uint); depth.Z = x + y (float) with a NaN at (12, 21) and +Inf at
// (13, 22). Part 1 "mask": tiled 4×4 tiles, data window (0, 0)-(6, 4), mask.Y = x·y (float).
constexpr int kX0 = 10, kY0 = 20, kW = 6, kH = 4;
constexpr int kMW = 7, kMH = 5;

void writeTestFile(const fs::path& file) {
    Imf::Header beauty(Imath::Box2i({kX0, kY0}, {kX0 + kW - 1, kY0 + kH - 1}),
                       Imath::Box2i({kX0, kY0}, {kX0 + kW - 1, kY0 + kH - 1}));
    beauty.setName("beauty");
    beauty.setType(Imf::SCANLINEIMAGE);
    for (const char* c : {"R", "G", "B", "A"})
        beauty.channels().insert(c, Imf::Channel(Imf::HALF));
    beauty.channels().insert("id", Imf::Channel(Imf::UINT));
    beauty.channels().insert("depth.Z", Imf::Channel(Imf::FLOAT));
    beauty.insert("owner", Imf::StringAttribute("a test of dvrx inspect"));
    beauty.insert("offset", Imf::V2iAttribute(Imath::V2i(3, -4)));

    // Parts share the display window (OpenEXR requires it); the data windows differ.
    Imf::Header mask(Imath::Box2i({kX0, kY0}, {kX0 + kW - 1, kY0 + kH - 1}),
                     Imath::Box2i({0, 0}, {kMW - 1, kMH - 1}));
    mask.setName("mask");
    mask.setType(Imf::TILEDIMAGE);
    mask.setTileDescription(Imf::TileDescription(4, 4, Imf::ONE_LEVEL));
    mask.channels().insert("mask.Y", Imf::Channel(Imf::FLOAT));

    Imf::MultiPartOutputFile out(file.c_str(), std::vector<Imf::Header>{beauty, mask}.data(), 2);

    std::vector<half> r(kW * kH), g(kW * kH), b(kW * kH), a(kW * kH);
    std::vector<uint32_t> id(kW * kH);
    std::vector<float> z(kW * kH);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            const int px = kX0 + x, py = kY0 + y, i = y * kW + x;
            r[i] = half(float(px) / 4.0f);
            g[i] = half(float(py) / 8.0f);
            b[i] = half(0.25f);
            a[i] = half(1.0f);
            id[i] = uint32_t(1000 * py + px);
            z[i] = float(px + py);
        }
    z[(21 - kY0) * kW + (12 - kX0)] = std::numeric_limits<float>::quiet_NaN();
    z[(22 - kY0) * kW + (13 - kX0)] = std::numeric_limits<float>::infinity();
    {
        Imf::OutputPart part(out, 0);
        Imf::FrameBuffer fb;
        const long shift = kX0 + long(kY0) * kW;
        auto slice = [&](Imf::PixelType t, void* data, size_t bytes) {
            return Imf::Slice(t, static_cast<char*>(data) - shift * long(bytes), bytes, bytes * kW);
        };
        fb.insert("R", slice(Imf::HALF, r.data(), sizeof(half)));
        fb.insert("G", slice(Imf::HALF, g.data(), sizeof(half)));
        fb.insert("B", slice(Imf::HALF, b.data(), sizeof(half)));
        fb.insert("A", slice(Imf::HALF, a.data(), sizeof(half)));
        fb.insert("id", slice(Imf::UINT, id.data(), sizeof(uint32_t)));
        fb.insert("depth.Z", slice(Imf::FLOAT, z.data(), sizeof(float)));
        part.setFrameBuffer(fb);
        part.writePixels(kH);
    }
    {
        std::vector<float> m(kMW * kMH);
        for (int y = 0; y < kMH; ++y)
            for (int x = 0; x < kMW; ++x)
                m[size_t(y * kMW + x)] = float(x * y);
        Imf::TiledOutputPart part(out, 1);
        Imf::FrameBuffer fb;
        fb.insert("mask.Y", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(m.data()), sizeof(float),
                                       sizeof(float) * kMW));
        part.setFrameBuffer(fb);
        part.writeTiles(0, part.numXTiles() - 1, 0, part.numYTiles() - 1);
    }
}

const ExrChannel& channel(const ExrPart& p, const std::string& name) {
    const ExrChannel* c = p.findChannel(name);
    INFO(name);
    REQUIRE(c);
    return *c;
}

} // namespace

TEST_CASE("inspect: a two-part file of half, uint and float channels, with closed-form statistics",
          "[io][inspect]") {
    const fs::path dir = test::scratchDir("inspect");
    const fs::path file = dir / "parts.exr";
    writeTestFile(file);
    // bandBytes 1: one row per band, so every band boundary is crossed.
    for (const int64_t band : {int64_t(1), int64_t(64) << 20}) {
        INFO("band bytes " << band);
        const ExrInspection info = inspectExr(file, true, band);
        REQUIRE(info.parts.size() == 2);
        const ExrPart& p = info.parts[0];
        CHECK(p.name == "beauty");
        CHECK(p.type == "scanlineimage");
        CHECK(p.dataWindow.minX == kX0);
        CHECK(p.dataWindow.maxY == kY0 + kH - 1);
        CHECK(p.compression == "zip");
        CHECK(channel(p, "R").type == "half");
        CHECK(channel(p, "id").type == "uint");
        CHECK(channel(p, "depth.Z").type == "float");
        // R = x/4 over x = 10..15: min 2.5, max 3.75, mean 12.5/4.
        const ExrChannel& r = channel(p, "R");
        CHECK(r.samples == kW * kH);
        CHECK(r.min == 2.5);
        CHECK(r.max == 3.75);
        CHECK(r.mean == Approx(12.5 / 4.0).epsilon(1e-12));
        // id = 1000·y + x: mean 1000·21.5 + 12.5, exact in uint32.
        const ExrChannel& id = channel(p, "id");
        CHECK(id.min == 20010);
        CHECK(id.max == 23015);
        CHECK(id.mean == Approx(21512.5).epsilon(1e-12));
        // depth.Z = x + y without the NaN (12 + 21) and the Inf (13 + 22): 22 finite samples.
        const ExrChannel& z = channel(p, "depth.Z");
        CHECK(z.nan == 1);
        CHECK(z.inf == 1);
        CHECK(z.min == 30);
        CHECK(z.max == 38);
        const double sumAll =
            double(kH) * (10 + 11 + 12 + 13 + 14 + 15) + double(kW) * (20 + 21 + 22 + 23);
        CHECK(z.mean == Approx((sumAll - 33 - 35) / 22.0).epsilon(1e-12));
        // Layers: the base layer's R, G, B, A together (in that order) and id; depth with Z.
        REQUIRE(p.layers.size() == 2);
        CHECK(p.layers[0].name.empty());
        CHECK(p.layers[0].colour == std::vector<std::string>{"R", "G", "B", "A"});
        CHECK(p.layers[0].others == std::vector<std::string>{"id"});
        CHECK(p.layers[1].name == "depth");
        CHECK(p.layers[1].others == std::vector<std::string>{"depth.Z"});
        // Attributes: strings in full, others by type and value.
        bool owner = false, offset = false;
        for (const ExrAttribute& a : p.attributes) {
            if (a.name == "owner") {
                owner = true;
                CHECK(a.type == "string");
                CHECK(a.value == "a test of dvrx inspect");
            }
            if (a.name == "offset") {
                offset = true;
                CHECK(a.type == "v2i");
                CHECK(a.value == "(3, -4)");
            }
        }
        CHECK(owner);
        CHECK(offset);
        CHECK_FALSE(p.legacyNames);
        // The tiled part: mask.Y = x·y over 7×5: mean = (Σx)(Σy)/35 = 21·10/35 = 6.
        const ExrPart& m = info.parts[1];
        CHECK(m.type == "tiledimage");
        const ExrChannel& my = channel(m, "mask.Y");
        CHECK(my.min == 0);
        CHECK(my.max == 24);
        CHECK(my.mean == Approx(6.0).epsilon(1e-12));
    }
    const nlohmann::json j = toJson(inspectExr(file));
    CHECK(j["parts"].size() == 2);
    CHECK(j["parts"][0]["channels"][0]["samples"].is_number_integer());
    CHECK(j["parts"][0]["data_window"] == nlohmann::json{kX0, kY0, kX0 + kW - 1, kY0 + kH - 1});
    fs::remove_all(dir);
}

TEST_CASE("inspect: one pixel's values, one channel and one colour layer as images",
          "[io][inspect]") {
    const fs::path dir = test::scratchDir("inspect-pixel");
    const fs::path file = dir / "parts.exr";
    writeTestFile(file);
    // Pixel (14, 22) in OpenEXR's pixel space.
    auto pixel = [&](int part, int x, int y) {
        std::map<std::string, double> v;
        for (const auto& pv : readExrPixel(file, part, x, y))
            v[pv.name] = pv.value;
        return v;
    };
    const auto v = pixel(0, 14, 22);
    CHECK(v.size() == 6);
    CHECK(v.at("R") == 3.5);
    CHECK(v.at("G") == 2.75);
    CHECK(v.at("A") == 1);
    CHECK(v.at("id") == 22014);
    CHECK(v.at("depth.Z") == 36);
    CHECK(std::isnan(pixel(0, 12, 21).at("depth.Z")));
    CHECK(pixel(0, 13, 22).at("depth.Z") == std::numeric_limits<double>::infinity());
    CHECK(pixel(1, 6, 4).at("mask.Y") == 24);
    CHECK_THROWS_AS(readExrPixel(file, 0, 9, 22), InputError); // left of the data window
    CHECK_THROWS_AS(readExrPixel(file, 2, 0, 0), InputError);  // no part 2

    const ExrInspection info = inspectExr(file, false);
    const ExrPart& p = info.parts[0];
    const ExrSelection colour = selectExrLayer(p, "RGBA");
    CHECK(colour.colour);
    CHECK(colour.channels.size() == 4);
    const ExrSelection id = selectExrLayer(p, "id");
    CHECK_FALSE(id.colour);
    const LayeredImage img = readExrChannels(file, p, id.channels, 1 << 20);
    CHECK(img.width() == kW);
    CHECK(img.height() == kH);
    CHECK(img.at("id", 0, 0) == 20010.0f);
    CHECK(img.at("id", 5, 3) == 23015.0f);
    const LayeredImage rgba = readExrChannels(file, p, colour.channels, 1 << 20);
    CHECK(rgba.at("R", 4, 2) == 3.5f);
    CHECK_THROWS_AS(readExrChannels(file, p, id.channels, 10), InputError); // over --max-pixels
    try {
        selectExrLayer(p, "nope");
        FAIL("no error");
    } catch (const InputError& e) {
        CHECK(e.field() == "--layer");
        CHECK(e.message().find("RGBA") != std::string::npos);
        CHECK(e.message().find("depth.Z") != std::string::npos);
    }
    fs::remove_all(dir);
}

TEST_CASE("inspect: dvrx's channel names before 2026-12 are shown under today's names",
          "[io][inspect]") {
    const fs::path dir = test::scratchDir("inspect-legacy");
    LayeredImage cmp(2, 1);
    for (const char* c : {"a.R", "a.A", "ncells.a", "ncells.b", "vdist.diff", "err.a"})
        cmp.addChannel(c, 1.0f);
    cmp.attributes()["dvrx:version"] = "0.0.9";
    writeExr(cmp, dir / "old.exr");
    const ExrPart p = inspectExr(dir / "old.exr").parts.at(0);
    CHECK(p.legacyNames);
    CHECK(channel(p, "a.ncells").name == "ncells.a");
    CHECK(channel(p, "ncells.a").canonical == "a.ncells"); // found by either name
    CHECK(channel(p, "diff.vdist").name == "vdist.diff");
    CHECK(channel(p, "a.err").name == "err.a");
    CHECK(channel(p, "a.R").name == "a.R");
    REQUIRE_FALSE(p.notes.empty());
    CHECK(p.notes.back().find("ncells.a -> a.ncells") != std::string::npos);
    // A single render's bare metric names.
    LayeredImage render(2, 1);
    for (const char* c : {"R", "G", "B", "A", "ncells", "first"})
        render.addChannel(c, 0.0f);
    render.attributes()["dvrx:version"] = "0.0.9";
    writeExr(render, dir / "render.exr");
    CHECK(channel(inspectExr(dir / "render.exr").parts.at(0), "metrics.ncells").name == "ncells");
    // Another program's file is not renamed.
    render.attributes().clear();
    writeExr(render, dir / "other.exr");
    const ExrPart other = inspectExr(dir / "other.exr").parts.at(0);
    CHECK_FALSE(other.legacyNames);
    CHECK(channel(other, "ncells").canonical == "ncells");
    fs::remove_all(dir);
}

TEST_CASE("exr names: the legacy to current renaming rules", "[io][inspect]") {
    for (const std::string& m : legacyMetricNames()) {
        INFO(m);
        CHECK(canonicalChannelName(m + ".a", true) == "a." + m);
        CHECK(canonicalChannelName(m + ".b", true) == "b." + m);
        CHECK(canonicalChannelName(m + ".diff", true) == "diff." + m);
        CHECK(canonicalChannelName(m, false) == "metrics." + m);
        // Idempotent: today's names map to themselves.
        for (const std::string& current : {"a." + m, "b." + m, "diff." + m})
            CHECK(canonicalChannelName(current, true) == current);
        CHECK(canonicalChannelName("metrics." + m, false) == "metrics." + m);
    }
    CHECK(canonicalChannelName("err.a", true) == "a.err");
    CHECK(canonicalChannelName("w.b", true) == "b.w");
    for (const char* keep : {"R", "A", "a.R", "diff.A", "sim.corr", "agree.tie", "a.w", "diff.a",
                             "sim.a", "agree.diff", "ncells", "x.y", ".a"})
        CHECK(canonicalChannelName(keep, true) == keep);
    for (const char* keep : {"R", "ncells.a", "foo", "metrics.other", "Z"})
        CHECK(canonicalChannelName(keep, false) == keep);
    CHECK(isComparisonChannelSet({"R", "a.R"}));
    CHECK_FALSE(isComparisonChannelSet({"R", "ncells", "b.R", "xa.R"}));
}

TEST_CASE("inspect: a file that is not an EXR is bad input naming the file", "[io][inspect]") {
    const fs::path dir = test::scratchDir("inspect-bad");
    test::writeText(dir / "not.exr", "this is text");
    try {
        inspectExr(dir / "not.exr");
        FAIL("no error");
    } catch (const InputError& e) {
        CHECK(e.file() == (dir / "not.exr").string());
        CHECK(e.message().find("not a valid OpenEXR file") != std::string::npos);
    }
    CHECK_THROWS_AS(inspectExr(dir / "absent.exr"), InputError);
    fs::remove_all(dir);
}
