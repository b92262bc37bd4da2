// The layered image and its OpenEXR file (SPEC §7): channels in insertion order, exact float32
// round trips, string attributes visible to exrheader, atomic writes that leave nothing behind.

#include <catch2/catch.hpp>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include "core/error.h"
#include "core/layered_image.h"
#include "io/exr.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using dvrx::InputError;
using dvrx::LayeredImage;

namespace {

/// Files in a folder (names only), to check that no temporary file is left over.
std::set<std::string> folderEntries(const fs::path& folder) {
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder))
        names.insert(entry.path().filename().string());
    return names;
}

bool haveTool(const std::string& tool) {
    return std::system(("command -v " + tool + " >/dev/null 2>&1").c_str()) == 0;
}

/// Run a shell command and return its stdout + stderr.
std::string runCapture(const std::string& command, const fs::path& scratch) {
    const fs::path out = scratch / "capture.txt";
    const int status = std::system((command + " >'" + out.string() + "' 2>&1").c_str());
    INFO(command << " returned " << status);
    CHECK(status == 0);
    return dvrx::test::readText(out);
}

/// An image whose every pixel differs, with awkward float values mixed in.
LayeredImage sampleImage(int w, int h) {
    LayeredImage image(w, h);
    const char* names[] = {"R", "G", "B", "A", "ncells", "a.R", "diff.A", "vdist"};
    int c = 0;
    for (const char* name : names) {
        std::vector<float>& values = image.addChannel(name);
        for (size_t i = 0; i < values.size(); ++i)
            values[i] = float(c) * 1000.0f + float(i) * 0.25f - 7.5f;
        ++c;
    }
    std::vector<float>& special = image.addChannel("special");
    const float awkward[] = {-1.0e30f,
                             3.4028e38f,
                             -0.0f,
                             1.0e-40f, // denormal
                             123456.789f,
                             -2.5f,
                             std::numeric_limits<float>::lowest(),
                             std::numeric_limits<float>::min()};
    for (size_t i = 0; i < special.size(); ++i)
        special[i] = awkward[i % std::size(awkward)];
    image.attributes()["dvrx:version"] = "0.1.0";
    image.attributes()["dvrx:algo"] = "ray-exact (step 0.5, threshold 0.06)";
    image.attributes()["dvrx:volume.sha256"] =
        "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855";
    image.attributes()["dvrx:empty"] = "";
    image.attributes()["dvrx:tf"] = "{\"points\": [[0, 0], [1, 0.5]]}\nsecond line";
    return image;
}

void requireBitIdentical(const LayeredImage& written, const LayeredImage& read) {
    REQUIRE(read.width() == written.width());
    REQUIRE(read.height() == written.height());
    const auto writtenNames = written.channelNames(), readNames = read.channelNames();
    REQUIRE(std::set<std::string>(readNames.begin(), readNames.end()) ==
            std::set<std::string>(writtenNames.begin(), writtenNames.end()));
    for (const std::string& name : writtenNames) {
        const auto& a = written.channel(name);
        const auto& b = read.channel(name);
        REQUIRE(b.size() == a.size());
        size_t mismatches = 0, first = 0;
        for (size_t i = 0; i < a.size(); ++i)
            if (std::bit_cast<std::uint32_t>(a[i]) != std::bit_cast<std::uint32_t>(b[i]) &&
                mismatches++ == 0)
                first = i;
        INFO("channel " << name << ": first mismatch at pixel " << first << ": " << a[first]
                        << " vs " << b[first]);
        CHECK(mismatches == 0);
    }
}

} // namespace

TEST_CASE("LayeredImage keeps channels in insertion order", "[io][exr]") {
    LayeredImage image(3, 2);
    CHECK(image.empty());
    CHECK(image.pixelCount() == 6);
    auto& ncells = image.addChannel("ncells", 2.0f);
    CHECK(ncells.size() == 6);
    CHECK(ncells[5] == 2.0f);
    image.addChannel("a.R");
    image.addChannel("B");
    ncells = std::vector<float>(6, 0.0f);
    image.addChannel("ncells", 9.0f)[4] = 4.0f; // existing channel: returned, not refilled
    CHECK(image.channelNames() == std::vector<std::string>{"ncells", "a.R", "B"});
    CHECK(image.at("ncells", 1, 1) == 4.0f);
    CHECK(image.at("ncells", 0, 0) == 0.0f);
    CHECK_FALSE(image.empty());
    CHECK(image.find("missing") == nullptr);
    CHECK(image.find("B") != nullptr);
    const LayeredImage& constImage = image;
    CHECK(constImage.find("a.R") == &constImage.channel("a.R"));
    CHECK_THROWS_AS(image.channel("nope"), std::out_of_range);
    CHECK_THROWS_WITH(image.channel("nope"), Catch::Contains("nope"));
}

TEST_CASE("EXR round trip is exact and keeps the attributes", "[io][exr]") {
    const fs::path dir = dvrx::test::scratchDir("exr-roundtrip");
    const fs::path file = dir / "out.exr";
    const LayeredImage image = sampleImage(7, 5);
    dvrx::writeExr(image, file);

    SECTION("values and channel set read back") {
        const LayeredImage read = dvrx::readExr(file);
        requireBitIdentical(image, read);
        CHECK(read.attributes() == image.attributes());
        CHECK(std::signbit(read.at("special", 2, 0))); // -0.0 stays negative zero
    }
    SECTION("no temporary file remains") {
        CHECK(folderEntries(dir) == std::set<std::string>{"out.exr"});
    }
    SECTION("overwriting an existing file replaces it") {
        LayeredImage other(2, 2);
        other.addChannel("R", 1.5f);
        dvrx::writeExr(other, file);
        const LayeredImage read = dvrx::readExr(file);
        CHECK(read.channelNames() == std::vector<std::string>{"R"});
        CHECK(read.at("R", 1, 1) == 1.5f);
        CHECK(folderEntries(dir) == std::set<std::string>{"out.exr"});
    }
    SECTION("exrheader lists channels (float), zip and every attribute") {
        if (!haveTool("exrheader")) {
            WARN("exrheader not installed; skipping the external check");
            return;
        }
        const std::string text = runCapture("exrheader '" + file.string() + "'", dir);
        INFO(text);
        for (const std::string& name : image.channelNames())
            CHECK_THAT(text, Catch::Contains("    " + name + ", 32-bit floating-point"));
        CHECK_THAT(text, Catch::Contains("compression (type compression): zip"));
        CHECK_THAT(text, Catch::Contains("dataWindow (type box2i): (0 0) - (6 4)"));
        CHECK_THAT(text, Catch::Contains("displayWindow (type box2i): (0 0) - (6 4)"));
        CHECK_THAT(text, Catch::Contains("dvrx:version (type string): \"0.1.0\""));
        CHECK_THAT(text, Catch::Contains("dvrx:algo (type string): "
                                         "\"ray-exact (step 0.5, threshold 0.06)\""));
        CHECK_THAT(text, Catch::Contains("dvrx:volume.sha256 (type string): \"e3b0c442"));
        CHECK_THAT(text, Catch::Contains("dvrx:empty (type string): \"\""));
        CHECK_THAT(text, Catch::Contains("dvrx:tf (type string)"));
    }
    fs::remove_all(dir);
}

TEST_CASE("EXR round trip of thin and single-pixel images", "[io][exr]") {
    const fs::path dir = dvrx::test::scratchDir("exr-sizes");
    const std::pair<int, int> sizes[] = {{1, 1}, {4096, 1}, {1, 4096}, {3, 1000}};
    for (const auto& [w, h] : sizes) {
        INFO("size " << w << "x" << h);
        const LayeredImage image = sampleImage(w, h);
        const fs::path file = dir / ("img_" + std::to_string(w) + "x" + std::to_string(h) + ".exr");
        dvrx::writeExr(image, file);
        requireBitIdentical(image, dvrx::readExr(file));
    }
    CHECK(folderEntries(dir).size() == std::size(sizes));
    fs::remove_all(dir);
}

TEST_CASE("writeExr refuses an image without channels", "[io][exr]") {
    // OpenEXR needs at least one channel; the caller always has R,G,B,A at least.
    const fs::path dir = dvrx::test::scratchDir("exr-nochannels");
    LayeredImage image(4, 3);
    image.attributes()["dvrx:note"] = "image alone";
    CHECK_THROWS_WITH(dvrx::writeExr(image, dir / "empty.exr"), Catch::Contains("no channels"));
    CHECK(folderEntries(dir).empty());
    fs::remove_all(dir);
}

TEST_CASE("writeExr failures leave no file behind", "[io][exr]") {
    const fs::path dir = dvrx::test::scratchDir("exr-fail");
    const LayeredImage image = sampleImage(4, 4);

    SECTION("a folder that does not exist") {
        const fs::path file = dir / "no-such-folder" / "out.exr";
        try {
            dvrx::writeExr(image, file);
            FAIL("writeExr did not throw");
        } catch (const InputError& e) {
            CHECK(e.field() == "-o");
            CHECK(e.value() == file.string());
            CHECK_THAT(e.message(), Catch::Contains("does not exist"));
        }
        CHECK_FALSE(fs::exists(dir / "no-such-folder"));
        CHECK(folderEntries(dir).empty());
    }
    SECTION("the output path is a folder") {
        fs::create_directory(dir / "taken.exr");
        CHECK_THROWS_AS(dvrx::writeExr(image, dir / "taken.exr"), InputError);
        CHECK(folderEntries(dir) == std::set<std::string>{"taken.exr"});
    }
    SECTION("OpenEXR rejects the header: the temporary file is removed") {
        // "compression" is a standard attribute of another type; OpenEXR throws on insert.
        LayeredImage bad = image;
        bad.attributes()["compression"] = "none";
        try {
            dvrx::writeExr(bad, dir / "bad.exr");
            FAIL("writeExr did not throw");
        } catch (const InputError& e) {
            CHECK(e.field() == "-o");
            CHECK_THAT(e.reason(), Catch::Contains("OpenEXR"));
        }
        CHECK(folderEntries(dir).empty());
    }
    SECTION("an empty image") {
        CHECK_THROWS_AS(dvrx::writeExr(LayeredImage(0, 5), dir / "zero.exr"), InputError);
        CHECK(folderEntries(dir).empty());
    }
    fs::remove_all(dir);
}

TEST_CASE("readExr names the file on bad input", "[io][exr]") {
    const fs::path dir = dvrx::test::scratchDir("exr-read");
    auto expectInputError = [](const fs::path& file, const std::string& reasonPart) {
        try {
            dvrx::readExr(file);
            FAIL("readExr did not throw for " << file);
        } catch (const InputError& e) {
            CHECK(e.file() == file.string());
            CHECK_THAT(e.reason(), Catch::Contains(reasonPart));
        }
    };
    SECTION("missing") {
        expectInputError(dir / "missing.exr", "not found");
    }
    SECTION("not an EXR") {
        dvrx::test::writeText(dir / "text.exr", "this is not an OpenEXR file\n");
        expectInputError(dir / "text.exr", "not a valid OpenEXR");
    }
    SECTION("empty file") {
        dvrx::test::writeText(dir / "empty.exr", "");
        expectInputError(dir / "empty.exr", "not a valid OpenEXR");
    }
    SECTION("truncated") {
        const LayeredImage image = sampleImage(64, 64);
        dvrx::writeExr(image, dir / "full.exr");
        const std::string bytes = dvrx::test::readText(dir / "full.exr");
        dvrx::test::writeText(dir / "cut.exr", bytes.substr(0, bytes.size() / 2));
        expectInputError(dir / "cut.exr", "not a valid OpenEXR");
    }
    fs::remove_all(dir);
}

TEST_CASE("readExr converts half channels and numeric attributes", "[io][exr]") {
    if (!haveTool("oiiotool")) {
        WARN("oiiotool not installed; skipping the half-float read check");
        return;
    }
    const fs::path dir = dvrx::test::scratchDir("exr-half");
    const fs::path file = dir / "half.exr";
    runCapture("oiiotool --pattern constant:color=0.5,-0.25 4x2 2 -d half --chnames ncells,vdist "
               "--attrib:type=int dvrx:n 7 --attrib:type=float dvrx:f 1.5 "
               "--attrib:type=string dvrx:s hello -o '" +
                   file.string() + "'",
               dir);
    const LayeredImage image = dvrx::readExr(file);
    REQUIRE(image.width() == 4);
    REQUIRE(image.height() == 2);
    CHECK(image.channelNames() == std::vector<std::string>{"ncells", "vdist"});
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 4; ++x) {
            CHECK(image.at("ncells", x, y) == 0.5f);
            CHECK(image.at("vdist", x, y) == -0.25f);
        }
    CHECK(image.attributes().at("dvrx:n") == "7");
    CHECK(image.attributes().at("dvrx:f") == "1.5");
    CHECK(image.attributes().at("dvrx:s") == "hello");
    CHECK(image.attributes().count("channels") == 0);
    CHECK(image.attributes().count("screenWindowCenter") == 0);
    fs::remove_all(dir);
}
