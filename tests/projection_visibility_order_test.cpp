// Orthographic visibility order: every cell comes before any cell behind it along the view.

#include <catch2/catch.hpp>

#include <map>

#include "projection/visibility_order.h"

using namespace dvrx::projection;

TEST_CASE("orthographic visibility order respects the view direction", "[projection]") {
    const glm::ivec3 dims(3, 4, 2);
    for (const glm::dvec3 dir : {glm::dvec3(1, 0.5, -0.2), glm::dvec3(-1, -1, 1),
                                 glm::dvec3(0, 0, -1), glm::dvec3(0.3, -1, 0)}) {
        for (Order order : {Order::FrontToBack, Order::BackToFront}) {
            std::map<std::tuple<int, int, int>, int> rank;
            int n = 0;
            forEachCellOrthographic(dims, dir, order, [&](glm::ivec3 c) {
                rank[{c.x, c.y, c.z}] = n++;
            });
            REQUIRE(n == 3 * 4 * 2);
            REQUIRE(rank.size() == size_t(n));
            // Face neighbours: the one the ray enters first must come first (front to back).
            for (auto& [c, r] : rank)
                for (int a = 0; a < 3; ++a) {
                    if (dir[a] == 0.0)
                        continue;
                    int nb[3] = {std::get<0>(c), std::get<1>(c), std::get<2>(c)};
                    nb[a] += dir[a] > 0 ? 1 : -1; // the neighbour behind along axis a
                    auto it = rank.find({nb[0], nb[1], nb[2]});
                    if (it == rank.end())
                        continue;
                    if (order == Order::FrontToBack)
                        CHECK(r < it->second);
                    else
                        CHECK(r > it->second);
                }
        }
    }
}
