// How the pixel probe compares two segment lists (crossval/probe.h compareProbeLists and its
// JSON): a difference of t, s, α, C only between segments of the same cells; otherwise which
// cells differ and whether any has α > 0 — the case of a list that skips transparent cells the
// other one walks, which once read "identical segment lists: no (max difference 0)".

#include <catch2/catch.hpp>

#include "crossval/probe.h"
#include "tests/test_support.h"

using namespace dvrx;
using crossval::PixelProbe;

namespace {

Segment seg(int64_t cell, double tIn, double alpha) {
    Segment s;
    s.cell = cell;
    s.tIn = tIn;
    s.tOut = tIn + 1;
    s.sIn = 0.1 * double(cell);
    s.sOut = s.sIn + 0.1;
    s.alpha = alpha;
    s.color = glm::dvec3(alpha * 0.5);
    return s;
}

PixelProbe probe(const std::string& name, const std::vector<Segment>& segs) {
    const Grid g =
        test::makeGrid({4, 4, 4}, glm::dvec3(1), glm::dvec3(0), [](int, int, int) { return 0.0; });
    return crossval::makePixelProbe(g, name, 3, 2, segs);
}

} // namespace

TEST_CASE("probe lists: the same cells, compared segment by segment", "[crossval][probe]") {
    const PixelProbe a = probe("a", {seg(1, 0, 0.5), seg(2, 1, 0.25)});
    Segment moved = seg(2, 1, 0.25);
    moved.tOut += 3e-7;
    const PixelProbe b = probe("b", {seg(1, 0, 0.5), moved});
    const auto c = crossval::compareProbeLists(a, b, 1e-9);
    CHECK(c.sameCells);
    REQUIRE(c.maxDifference);
    CHECK(*c.maxDifference == Approx(3e-7).epsilon(1e-6));
    CHECK_FALSE(c.identical); // 3e-7 > 1e-9
    CHECK(crossval::compareProbeLists(a, b, 1e-6).identical);
    const nlohmann::json j = crossval::pixelProbeJson({a, b}, 1e-9);
    CHECK(j["same_cells"] == true);
    CHECK(j["max_difference"].get<double>() == Approx(3e-7).epsilon(1e-6));
    CHECK_FALSE(j.contains("cell_differences"));
}

TEST_CASE("probe lists: lists that differ only by transparent cells say so", "[crossval][probe]") {
    // a walks the transparent cells 1 and 4 that b skips; the cells with α > 0 are equal.
    const PixelProbe a = probe("a", {seg(1, 0, 0), seg(2, 1, 0.5), seg(3, 2, 0.25), seg(4, 3, 0)});
    const PixelProbe b = probe("b", {seg(2, 1, 0.5), seg(3, 2, 0.25)});
    const auto c = crossval::compareProbeLists(a, b, 1e-9);
    CHECK_FALSE(c.sameCells);
    CHECK_FALSE(c.identical);
    CHECK_FALSE(c.maxDifference); // no difference of t or α between different cells
    REQUIRE(c.onlyA.size() == 2);
    CHECK(c.onlyA[0].cell == 1);
    CHECK(c.onlyA[0].segment == 0);
    CHECK(c.onlyA[1].cell == 4);
    CHECK(c.onlyA[1].segment == 3);
    CHECK(c.onlyB.empty());
    CHECK_FALSE(c.unmatchedHaveAlpha);
    REQUIRE(c.firstDifference);
    CHECK(*c.firstDifference == 0);
    CHECK(c.firstCellA == 1);
    CHECK(c.firstCellB == 2);
    CHECK(c.sameCellsWithAlpha);
    REQUIRE(c.maxDifferenceWithAlpha);
    CHECK(*c.maxDifferenceWithAlpha == 0);
    const nlohmann::json j = crossval::pixelProbeJson({a, b}, 1e-9);
    CHECK(j["identical"] == false);
    CHECK(j["max_difference"].is_null());
    const auto& d = j.at("cell_differences");
    CHECK(d["only_a"].size() == 2);
    CHECK(d["only_a"][1]["cell"] == 4);
    CHECK(d["any_alpha"] == false);
    CHECK(d["same_cells_with_alpha"] == true);
    CHECK(d["max_difference_with_alpha"] == 0.0);
    CHECK(d["first"]["cell_b"] == 2);
}

TEST_CASE("probe lists: a cell with alpha > 0 in one list only", "[crossval][probe]") {
    const PixelProbe a = probe("a", {seg(2, 1, 0.5), seg(3, 2, 0.25)});
    const PixelProbe b = probe("b", {seg(2, 1, 0.5), seg(7, 2, 0.25), seg(3, 3, 0)});
    const auto c = crossval::compareProbeLists(a, b, 1e-9);
    CHECK_FALSE(c.sameCells);
    REQUIRE(c.onlyB.size() == 1);
    CHECK(c.onlyB[0].cell == 7);
    CHECK(c.onlyB[0].ijk == glm::ivec3(1, 2, 0)); // 7 = 1 + 3·2 in a 3×3×3-cell grid
    CHECK(c.onlyA.empty());                       // cell 3 is in both (with α 0.25 and 0)
    CHECK(c.unmatchedHaveAlpha);
    CHECK_FALSE(c.sameCellsWithAlpha);
    CHECK_FALSE(c.maxDifferenceWithAlpha);
    CHECK(*c.firstDifference == 1);
}
