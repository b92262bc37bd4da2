// The demo's report (`make demo`: dvrx compare scenes/demo.json --report) reads as numbers: no
// table cell or text block of the page is longer than a bound (the summary's pixel probe once
// dumped its whole segment list, 169 000 characters), the probe's segment lists are in a linked
// probe.json, and the page's summary counts the segments that probe.json holds.

#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// HTML text back to the characters it escapes (the page's escapes: & < > ").
std::string unescapeHtml(std::string s) {
    for (const auto& [from, to] : {std::pair<std::string, std::string>{"&lt;", "<"},
                                   {"&gt;", ">"},
                                   {"&quot;", "\""},
                                   {"&#39;", "'"},
                                   {"&amp;", "&"}}) {
        for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + 1))
            s.replace(at, from.size(), to);
    }
    return s;
}

} // namespace

TEST_CASE("the demo report shows numbers and links the probe data as probe.json",
          "[apps][report]") {
    const fs::path dir = dvrx::test::scratchDir("demo-report");
    const std::string scene = (dvrx::test::sourceDir() / "scenes" / "demo.json").string();
    const auto r =
        dvrx::test::runDvrx("compare '" + scene + "' -o '" + (dir / "compare.exr").string() +
                            "' --report '" + (dir / "report").string() + "' --quiet");
    INFO(r.err);
    REQUIRE((r.exitCode == 0 || r.exitCode == 1)); // as `make demo` runs it
    const std::string html = dvrx::test::readText(dir / "report" / "index.html");
    REQUIRE_FALSE(html.empty());

    // No cell or text block longer than the bound (data: URIs of pictures are attributes, not
    // text). The longest left is the folded summary JSON, about 8 000 characters.
    constexpr size_t kMaxCell = 12000;
    size_t longest = 0, blocks = 0;
    for (const std::string tag : {"td", "th", "pre", "code", "figcaption"}) {
        for (size_t at = html.find("<" + tag); at != std::string::npos;
             at = html.find("<" + tag, at + 1)) {
            const char next = html[at + 1 + tag.size()];
            if (next != '>' && next != ' ')
                continue; // another tag with this prefix
            const size_t open = html.find('>', at);
            const size_t close = html.find("</" + tag + ">", open);
            REQUIRE(close != std::string::npos);
            ++blocks;
            longest = std::max(longest, close - open - 1);
        }
    }
    INFO("longest of " << blocks << " cells and blocks: " << longest << " characters");
    CHECK(blocks > 50);
    CHECK(longest <= kMaxCell);

    // probe.json parses and holds both segment lists of the probed pixel.
    const fs::path probeFile = dir / "report" / "probe.json";
    REQUIRE(fs::exists(probeFile));
    const json probe = json::parse(dvrx::test::readText(probeFile));
    const json& pixel = probe.at("pixel_probe");
    REQUIRE(pixel.at("algorithms").size() == 2);
    CHECK(pixel.at("algorithms")[0].at("name") == "proj-gouraud");
    CHECK(pixel.at("algorithms")[1].at("name") == "ray-face-data");
    for (const json& a : pixel.at("algorithms")) {
        INFO(a.at("name"));
        REQUIRE(a.at("segments").size() > 10);
        double tPrevious = -1e300, aPrevious = 0;
        for (const json& s : a.at("segments")) {
            for (const char* key : {"cell", "t_in", "t_out", "alpha", "A", "w"})
                CHECK(s.contains(key));
            // Segments are in ray order and A accumulates (the probe's contract).
            CHECK(s.at("t_in").get<double>() >= tPrevious - 1e-9);
            CHECK(s.at("A").get<double>() >= aPrevious - 1e-12);
            tPrevious = s.at("t_out").get<double>();
            aPrevious = s.at("A").get<double>();
        }
    }
    // The page links it, plots it (the SVG), and its summary JSON counts the same segments.
    CHECK(html.find("<a href=\"probe.json\">probe.json</a>") != std::string::npos);
    CHECK(html.find("data:image/svg+xml;base64,") != std::string::npos);
    const size_t label = html.find("<summary>summary as JSON");
    REQUIRE(label != std::string::npos);
    const size_t begin = html.find("<pre>", label) + 5, end = html.find("</pre>", begin);
    const json summary = json::parse(unescapeHtml(html.substr(begin, end - begin)));
    const json& shown = summary.at("probe_pixel");
    CHECK(shown.at("file") == "probe.json");
    CHECK(shown.at("pixel") == pixel.at("pixel"));
    for (size_t i = 0; i < 2; ++i) {
        CHECK(shown.at("algorithms")[i].at("segments") ==
              pixel.at("algorithms")[i].at("segments").size());
        CHECK(shown.at("algorithms")[i].at("A") ==
              pixel.at("algorithms")[i].at("segments").back().at("A"));
    }
    fs::remove_all(dir);
}
