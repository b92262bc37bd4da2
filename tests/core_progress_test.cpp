// Progress on a terminal (core/progress.h): the line with its time left at the rate so far, and
// the note for a slow step (loading a volume) that appears only when the step outlasts its delay.

#include <catch2/catch.hpp>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "core/progress.h"

using namespace dvrx;

TEST_CASE("progress line: percent, seconds and the time left at the rate so far", "[core]") {
    // A quarter done after 10 s: the rest takes 3 times as long, 30 s.
    const std::string quarter = progressLine("render", 0.25, 10.0, false);
    CHECK(quarter.find(" 25.0%") != std::string::npos);
    CHECK(quarter.find("10.00s") != std::string::npos);
    CHECK(quarter.find("ETA 30s") != std::string::npos);
    CHECK(quarter.find("[########") != std::string::npos); // 7.5 of 30 characters: 8
    CHECK(progressLine("render", 0.5, 100.0, false).find("ETA 1m40s") != std::string::npos);
    CHECK(progressLine("render", 0.1, 1000.0, false).find("ETA 2h30m") != std::string::npos);
    // No estimate before 1 % of the work, nor on the final line (which says 100 %).
    CHECK(progressLine("render", 0.005, 1.0, false).find("ETA") == std::string::npos);
    const std::string final = progressLine("render", 0.7, 3.0, true);
    CHECK(final.find("ETA") == std::string::npos);
    CHECK(final.find("100.0%") != std::string::npos);
    CHECK(durationText(59.4) == "59s");
    CHECK(durationText(125) == "2m05s");
    CHECK(durationText(7260) == "2h01m");
    CHECK(durationText(-3) == "0s");
}

TEST_CASE("slow step notice: printed after its delay, with the time taken, silent when quick",
          "[core]") {
    std::vector<std::string> said;
    {
        SlowStepNotice n("loading volume v.raw", false, 0.02,
                         [&](const std::string& s) { said.push_back(s); });
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    REQUIRE(said.size() == 2);
    CHECK(said[0] == "loading volume v.raw ...");
    CHECK(said[1].rfind(" done (", 0) == 0);
    CHECK(said[1].back() == '\n');
    said.clear();
    {
        SlowStepNotice n("loading volume v.raw", false, 30.0,
                         [&](const std::string& s) { said.push_back(s); });
    } // ends at once: nothing printed, and the destructor does not wait 30 s
    CHECK(said.empty());
    {
        SlowStepNotice n("now", false, 0.0, [&](const std::string& s) { said.push_back(s); });
        REQUIRE(said.size() == 1); // a delay of 0: at once
        CHECK(said[0] == "now ...");
    }
    CHECK(said.size() == 2);
}
