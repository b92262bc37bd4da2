// The report (SPEC §7): one self-contained, offline HTML page. Built here from a synthetic
// comparison (layers made in code), then checked as text (no outside references, every image a
// data: URI equal to the PNG beside it, the summary values in the table) and, when Debian's
// Chromium is installed, rendered by a real browser and checked for content.

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <stb/stb_image.h>

#include "core/error.h"
#include "report/report.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using dvrx::InputError;
using dvrx::LayeredImage;
using dvrx::report::ReportInput;
using dvrx::report::ReportSummary;
using dvrx::report::writeReport;

namespace {

constexpr int kWidth = 40, kHeight = 30;

/// A comparison of two made-up algorithms: a is a soft disc, b the same disc shifted by 3
/// pixels; ncells counts rings; sim/agree are 1 inside the overlap.
LayeredImage syntheticComparison() {
    LayeredImage img(kWidth, kHeight);
    const auto disc = [](int x, int y, double cx) {
        const double r = std::hypot(x - cx, y - 14.0);
        return std::clamp(1.0 - r / 12.0, 0.0, 1.0);
    };
    for (const char* side : {"a", "b"}) {
        const double cx = side[0] == 'a' ? 19.0 : 22.0;
        auto& r = img.addChannel(std::string(side) + ".R");
        auto& g = img.addChannel(std::string(side) + ".G");
        auto& b = img.addChannel(std::string(side) + ".B");
        auto& a = img.addChannel(std::string(side) + ".A");
        auto& n = img.addChannel(std::string(side) + ".ncells");
        for (int y = 0; y < kHeight; ++y)
            for (int x = 0; x < kWidth; ++x) {
                const size_t i = size_t(y) * kWidth + size_t(x);
                const double o = disc(x, y, cx);
                r[i] = float(o * 0.9);
                g[i] = float(o * (0.3 + 0.02 * x));
                b[i] = float(o * 0.5);
                a[i] = float(o);
                n[i] = float(std::floor(std::hypot(x - cx, y - 14.0) / 3.0));
            }
    }
    for (const char* c : {"R", "G", "B", "A"}) {
        const auto& a = img.channel(std::string("a.") + c);
        const auto& b = img.channel(std::string("b.") + c);
        auto& d = img.addChannel(std::string("diff.") + c);
        for (size_t i = 0; i < d.size(); ++i)
            d[i] = a[i] - b[i];
    }
    {
        const auto& a = img.channel("a.ncells");
        const auto& b = img.channel("b.ncells");
        auto& d = img.addChannel("diff.ncells");
        auto& jac = img.addChannel("sim.jaccard");
        auto& agree = img.addChannel("agree.cells");
        for (size_t i = 0; i < d.size(); ++i) {
            d[i] = a[i] - b[i];
            jac[i] = 1.0f / (1.0f + std::abs(d[i]));
            agree[i] = d[i] == 0.0f ? 1.0f : 0.0f;
        }
    }
    img.attributes()["dvrx:version"] = "0.1.0";
    img.attributes()["dvrx:a.algorithm"] = "proj-gouraud";
    img.attributes()["dvrx:b.algorithm"] = "ray-face-data";
    img.attributes()["dvrx:threshold"] = "0.06";
    img.attributes()["dvrx:a.timeRenderSeconds"] = "0.125";
    img.attributes()["dvrx:camera"] =
        R"({"projection":"orthographic","eye":[1,2,3],"center":[0,0,0],"up":[0,1,0],"width":4.5})";
    return img;
}

ReportSummary syntheticSummary() {
    using dvrx::crossval::ChannelDiff;
    ReportSummary s;
    ChannelDiff r;
    r.channel = "diff.R";
    r.rms = 0.0123;
    r.meanAbs = 0.00456;
    r.maxAbs = 0.5;
    r.maxX = 3;
    r.maxY = 4;
    r.psnr = 38.2;
    r.overTolerance = 17;
    r.pixels = 1200;
    ChannelDiff a;
    a.channel = "diff.A";
    a.maxX = 7;
    a.maxY = 8;
    a.psnr = std::numeric_limits<double>::infinity();
    a.pixels = 1200;
    ChannelDiff n;
    n.channel = "diff.ncells";
    n.rms = 0.5;
    n.maxAbs = 3;
    n.maxX = 9;
    n.maxY = 10;
    n.psnr = 6.02;
    n.overTolerance = 41;
    n.pixels = 1200;
    s.layers = {r, a, n};
    s.pass = false;
    s.facts = {{"algorithms", "proj-gouraud (a) vs ray-face-data (b)"},
               {"render seconds", "a 0.125, b 0.25"}};
    s.json = {{"a", "proj-gouraud"}, {"b", "ray-face-data"}, {"pass", false}};
    return s;
}

ReportInput syntheticInput(const LayeredImage& layers) {
    ReportInput in;
    in.layers = &layers;
    in.summary = syntheticSummary();
    in.title = "proj-gouraud vs ray-face-data on <synthetic> & co";
    in.command = "dvrx compare scenes/x.json --report out";
    in.scene = {{"name", "synthetic"}, {"threshold", 0.06}};
    return in;
}

std::vector<std::string> attributeValues(const std::string& html, const std::string& attr) {
    std::vector<std::string> values;
    const std::regex re("\\b" + attr + "\\s*=\\s*\"([^\"]*)\"", std::regex::icase);
    for (auto it = std::sregex_iterator(html.begin(), html.end(), re); it != std::sregex_iterator();
         ++it)
        values.push_back((*it)[1].str());
    return values;
}

std::string base64Decode(const std::string& text) {
    std::string out;
    unsigned buffer = 0;
    int bits = 0;
    for (char c : text) {
        int v;
        if (c >= 'A' && c <= 'Z')
            v = c - 'A';
        else if (c >= 'a' && c <= 'z')
            v = c - 'a' + 26;
        else if (c >= '0' && c <= '9')
            v = c - '0' + 52;
        else if (c == '+')
            v = 62;
        else if (c == '/')
            v = 63;
        else
            break; // '=' padding ends the data
        buffer = (buffer << 6) | unsigned(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out += char((buffer >> bits) & 0xff);
        }
    }
    return out;
}

} // namespace

TEST_CASE("report: one offline page, every image inlined", "[report][report]") {
    const LayeredImage layers = syntheticComparison();
    const fs::path dir = dvrx::test::scratchDir("report") / "nested" / "report";
    writeReport(dir, syntheticInput(layers)); // creates the nested folder
    REQUIRE(fs::exists(dir / "index.html"));
    const std::string html = dvrx::test::readText(dir / "index.html");
    INFO("report at " << (dir / "index.html").string());

    SECTION("no outside references") {
        for (const char* attr : {"src", "href"})
            for (const std::string& v : attributeValues(html, attr)) {
                INFO(attr << "=" << v.substr(0, 60));
                CHECK(v.find("http://") == std::string::npos);
                CHECK(v.find("https://") == std::string::npos);
                CHECK(v.find("//") != 0);
            }
        CHECK(html.find("<script") == std::string::npos);
        CHECK(html.find("<link") == std::string::npos);
        CHECK(html.find("@import") == std::string::npos);
        CHECK(html.find("url(") == std::string::npos);
    }

    SECTION("every <img> is a data: URI equal to the PNG beside the page") {
        const std::regex imgRe("<img\\b[^>]*>");
        int images = 0;
        for (auto it = std::sregex_iterator(html.begin(), html.end(), imgRe);
             it != std::sregex_iterator(); ++it, ++images) {
            const std::string tag = it->str();
            const auto src = attributeValues(tag, "src");
            REQUIRE(src.size() == 1);
            INFO(tag.substr(0, 80));
            CHECK(src[0].rfind("data:image/", 0) == 0);
        }
        // a, b over black and white, 4 diffs, the signed RGB difference, ncells a/b colour +
        // grey + diff, sim, agree.
        CHECK(images == 4 + 4 + 1 + 5 + 2);

        // The image of a: its data URI decodes to the bytes of a.png.
        const std::regex aRe("alt=\"a\\.png\"[^>]*src=\"data:image/png;base64,([^\"]*)\"");
        std::smatch m;
        REQUIRE(std::regex_search(html, m, aRe));
        CHECK(base64Decode(m[1].str()) == dvrx::test::readText(dir / "a.png"));
    }

    SECTION("the PNGs are written beside index.html") {
        for (const char* f : {"a.png", "b.png", "a.over-white.png", "diff.R.png", "diff.A.png",
                              "a.ncells.png", "b.ncells.png", "diff.ncells.png",
                              "a.ncells.grey.png", "sim.jaccard.png", "agree.cells.png"}) {
            INFO(f);
            CHECK(fs::file_size(dir / f) > 0);
        }
        // No temporary files are left.
        for (const auto& e : fs::directory_iterator(dir))
            CHECK(e.path().string().find(".tmp-") == std::string::npos);
    }

    SECTION("summary, command, scene and attributes are in the page") {
        for (const char* text : {"0.0123",
                                 "0.00456",
                                 "38.2",
                                 "(3, 4)",
                                 "(7, 8)",
                                 "(9, 10)",
                                 "41",
                                 "1200",
                                 "a 0.125, b 0.25",
                                 "∞",
                                 "class=\"badge fail\"",
                                 "dvrx compare scenes/x.json --report out",
                                 "&quot;name&quot;: &quot;synthetic&quot;",
                                 "dvrx:a.algorithm",
                                 "proj-gouraud",
                                 "dvrx:a.timeRenderSeconds",
                                 "0.125",
                                 "<details>",
                                 "diff.ncells",
                                 "sim.jaccard",
                                 "agree.cells"}) {
            INFO(text);
            CHECK(html.find(text) != std::string::npos);
        }
        // PSNR is for colour layers only: diff.ncells's 6.02 is not shown.
        const size_t table = html.find("<table class=\"layers\">");
        REQUIRE(table != std::string::npos);
        const std::string layersTable = html.substr(table, html.find("</table>", table) - table);
        CHECK(layersTable.find("38.2") != std::string::npos);
        CHECK(layersTable.find("6.02") == std::string::npos);
        // The title is escaped, not markup.
        CHECK(html.find("&lt;synthetic&gt; &amp; co") != std::string::npos);
        CHECK(html.find("<synthetic>") == std::string::npos);
    }
}

TEST_CASE("report: odd summaries and extras do not break it", "[report][report]") {
    const LayeredImage layers = syntheticComparison();
    const fs::path dir = dvrx::test::scratchDir("report-odd");
    const fs::path extrasDir = dvrx::test::scratchDir("report-extras");
    dvrx::test::writeText(extrasDir / "probe.svg",
                          "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"10\" height=\"10\">"
                          "<rect width=\"10\" height=\"10\" fill=\"red\"/></svg>");
    dvrx::test::writeText(extrasDir / "probe.json", "{\"pixel\": [3, 4], \"note\": \"<b>\"}");

    ReportSummary empty;
    ReportSummary passOnly;
    passOnly.pass = true;
    ReportSummary odd; // a NaN and an infinite value, markup in a fact, no pixel
    dvrx::crossval::ChannelDiff d;
    d.channel = "diff.G";
    d.rms = std::numeric_limits<double>::quiet_NaN();
    d.maxAbs = std::numeric_limits<double>::infinity();
    d.psnr = 1.5;
    odd.layers = {d};
    odd.facts = {{"<note>", "a & b"}};
    for (const ReportSummary* summary : {&empty, &passOnly, &odd}) {
        ReportInput in;
        in.layers = &layers;
        in.summary = *summary;
        in.extras = {{extrasDir / "probe.svg", "pixel probe"},
                     {extrasDir / "probe.json", "probe JSON"},
                     {extrasDir / "absent.png", "gone"}};
        REQUIRE_NOTHROW(writeReport(dir, in));
        const std::string html = dvrx::test::readText(dir / "index.html");
        CHECK(html.find("data:image/svg+xml;base64,") != std::string::npos);
        CHECK(html.find("&lt;b&gt;") != std::string::npos);
        CHECK(html.find("gone") != std::string::npos);
        if (summary == &empty)
            CHECK(html.find("No summary was given") != std::string::npos);
        if (summary == &passOnly)
            CHECK(html.find("badge pass") != std::string::npos);
        if (summary == &odd) {
            CHECK(html.find("&lt;note&gt;") != std::string::npos);
            CHECK(html.find("a &amp; b") != std::string::npos);
            CHECK(html.find("∞") != std::string::npos); // the infinite max |Δ|
            CHECK(html.find("<note>") == std::string::npos);
        }
    }
}

TEST_CASE("report: a single render and a tiny image", "[report][report]") {
    LayeredImage img(3, 2);
    for (const char* c : {"R", "G", "B", "A", "metrics.ncells", "custom"}) {
        auto& v = img.addChannel(c);
        for (size_t i = 0; i < v.size(); ++i)
            v[i] = float(i) / 5.0f;
    }
    const fs::path dir = dvrx::test::scratchDir("report-single");
    ReportInput in;
    in.layers = &img;
    REQUIRE_NOTHROW(writeReport(dir, in));
    const std::string html = dvrx::test::readText(dir / "index.html");
    CHECK(fs::exists(dir / "image.png"));
    CHECK(fs::exists(dir / "metrics.ncells.png"));
    CHECK(fs::exists(dir / "custom.png"));
    CHECK(html.find("No summary was given") != std::string::npos);
}

TEST_CASE("report: the sculpted surface section", "[report][report]") {
    LayeredImage layers = syntheticComparison();
    for (const char* role : {"a", "b"}) {
        const auto& n = layers.channel(std::string(role) + ".ncells");
        auto& d = layers.addChannel(std::string(role) + ".pdepth");
        auto& r = layers.addChannel(std::string(role) + ".reached");
        for (size_t i = 0; i < d.size(); ++i) {
            d[i] = 0.5f * n[i];
            r[i] = n[i] < 5 ? 1.0f : 0.0f;
        }
    }
    const fs::path dir = dvrx::test::scratchDir("report-sculpted");
    dvrx::test::writeText(dir / "sculpted.a.wrl", "#VRML V2.0 utf8\n");
    writeReport(dir, syntheticInput(layers));
    const std::string html = dvrx::test::readText(dir / "index.html");
    CHECK(fs::file_size(dir / "sculpted.a.png") > 0);
    CHECK(fs::file_size(dir / "sculpted.b.png") > 0);
    CHECK(html.find("id=\"sculpted\"") != std::string::npos);
    CHECK(html.find("href=\"sculpted.a.wrl\"") != std::string::npos); // relative, offline
    CHECK(html.find("href=\"sculpted.b.wrl\"") == std::string::npos); // not there
}

TEST_CASE("report: a folder that cannot be created is bad input", "[report][report]") {
    const LayeredImage layers = syntheticComparison();
    const fs::path dir = dvrx::test::scratchDir("report-bad");
    dvrx::test::writeText(dir / "file", "x");
    for (const fs::path& bad : {dir / "file", dir / "file" / "below"}) {
        INFO(bad.string());
        try {
            writeReport(bad, syntheticInput(layers));
            FAIL("no error");
        } catch (const InputError& e) {
            CHECK(e.field() == "--report");
            CHECK(e.value() == bad.string());
        }
    }
}

TEST_CASE("report: renders in headless Chromium", "[report][report][browser]") {
    const fs::path chromium = "/usr/bin/chromium";
    if (!fs::exists(chromium)) {
        WARN("/usr/bin/chromium not installed: browser rendering of the report not checked");
        return;
    }
    const LayeredImage layers = syntheticComparison();
    const fs::path dir = dvrx::test::scratchDir("report-browser");
    writeReport(dir / "report", syntheticInput(layers));
    const fs::path shot = dir / "shot.png";
    const fs::path profile = dir / "profile";
    const std::string command =
        "timeout 90 " + chromium.string() +
        " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
        " --disable-background-networking --disable-component-update --disable-sync"
        " --user-data-dir='" +
        profile.string() + "' --screenshot='" + shot.string() +
        "' --window-size=1200,1600 'file://" + (dir / "report" / "index.html").string() + "' >'" +
        (dir / "chromium.log").string() + "' 2>&1";
    const int status = std::system(command.c_str());
    INFO("command: " << command);
    INFO("log: " << dvrx::test::readText(dir / "chromium.log").substr(0, 2000));
    REQUIRE(status == 0);
    REQUIRE(fs::exists(shot));

    int w = 0, h = 0, n = 0;
    std::unique_ptr<unsigned char, void (*)(void*)> rgb(stbi_load(shot.c_str(), &w, &h, &n, 3),
                                                        stbi_image_free);
    REQUIRE(rgb);
    CHECK(w == 1200);
    CHECK(h == 1600);
    // A blank page has one colour; the header, text, images and colour bars give hundreds.
    std::set<unsigned> colours;
    for (size_t i = 0; i < size_t(w) * size_t(h); ++i) {
        const unsigned char* p = rgb.get() + 3 * i;
        colours.insert((unsigned(p[0]) << 16) | (unsigned(p[1]) << 8) | p[2]);
    }
    INFO("distinct colours: " << colours.size());
    CHECK(colours.size() > 200);
}
