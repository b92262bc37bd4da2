// The data search path (SPEC §9, io/data_path.h): a relative volume.file is looked up next to the
// scene, then in each DVRX_DATA folder, then in the project's data/; a missing file's error names
// every folder searched and `make data`; the scenes in scenes/ name their files by plain name.

#include <catch2/catch.hpp>

#include <cstdlib>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/data_path.h"
#include "io/scene.h"
#include "tests/catch_support.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using dvrx::test::catchInputError;
using nlohmann::json;

namespace {

/// Sets DVRX_DATA for one test and puts back what was there.
class DataEnv {
public:
    explicit DataEnv(const std::optional<std::string>& value) {
        if (const char* old = std::getenv("DVRX_DATA"))
            m_old = old;
        if (value)
            ::setenv("DVRX_DATA", value->c_str(), 1);
        else
            ::unsetenv("DVRX_DATA");
    }
    ~DataEnv() {
        if (m_old)
            ::setenv("DVRX_DATA", m_old->c_str(), 1);
        else
            ::unsetenv("DVRX_DATA");
    }

private:
    std::optional<std::string> m_old;
};

/// A 2×2×2 uint8 raw volume whose every sample is `v`.
void writeRaw(const fs::path& p, char v) {
    fs::create_directories(p.parent_path());
    dvrx::test::writeText(p, std::string(8, v));
}

json rawScene(const std::string& file) {
    return {{"volume", {{"file", file}, {"dims", {2, 2, 2}}, {"dtype", "uint8"}}},
            {"transfer_function", {{"points", {{0, 1, 1, 1, 0.5}, {255, 1, 1, 1, 0.5}}}}}};
}

} // namespace

TEST_CASE("data path: the scene folder, then DVRX_DATA in order, then the project data folder",
          "[io][data]") {
    const fs::path root = dvrx::test::scratchDir("data-path");
    const fs::path scene = root / "scenes" / "s.json";
    fs::create_directories(scene.parent_path());
    const fs::path d1 = root / "d1", d2 = root / "d2";
    writeRaw(d1 / "v.raw", 1);
    writeRaw(d2 / "v.raw", 2);
    writeRaw(d2 / "only2.raw", 3);

    const DataEnv env(d1.string() + "::" + d2.string() + ":"); // empty entries name no folder
    const auto path = dvrx::dataSearchPath(scene);
    REQUIRE(path.size() == 4);
    CHECK(path[0] == scene.parent_path());
    CHECK(path[1] == d1);
    CHECK(path[2] == d2);
    CHECK(path[3] == dvrx::projectDataDir());
    CHECK(dvrx::projectDataDir() == dvrx::test::sourceDir() / "data");

    // The first DVRX_DATA folder that has the file wins; the second is reached for the others.
    CHECK(dvrx::findDataFile("v.raw", scene) == d1 / "v.raw");
    CHECK(dvrx::findDataFile("only2.raw", scene) == d2 / "only2.raw");
    CHECK(dvrx::parseScene(rawScene("v.raw"), scene).grid.value(0, 0, 0) == 1.0f);
    CHECK(dvrx::parseScene(rawScene("only2.raw"), scene).grid.value(1, 1, 1) == 3.0f);
    // Next to the scene comes first; a relative path with folders works as before.
    writeRaw(scene.parent_path() / "v.raw", 4);
    CHECK(dvrx::parseScene(rawScene("v.raw"), scene).grid.value(0, 0, 0) == 4.0f);
    CHECK(dvrx::parseScene(rawScene("../d2/v.raw"), scene).grid.value(0, 0, 0) == 2.0f);
    // An absolute path is itself.
    CHECK(dvrx::findDataFile(d2 / "v.raw", scene) == d2 / "v.raw");
    // A scene without a folder looks in the current folder first.
    CHECK(dvrx::dataSearchPath("s.json").front() == ".");
    CHECK(dvrx::dataSearchPath("").front() == ".");
    fs::remove_all(root);
}

TEST_CASE("data path: a missing file names every folder searched and make data", "[io][data]") {
    const fs::path root = dvrx::test::scratchDir("data-missing");
    const fs::path scene = root / "s.json";
    const fs::path d1 = root / "first", d2 = root / "second";
    const DataEnv env(d1.string() + ":" + d2.string());
    dvrx::test::writeText(scene, rawScene("nowhere_2x2x2_uint8.raw").dump());
    const dvrx::InputError e = catchInputError([&] { dvrx::loadScene(scene); });
    CHECK(e.file() == scene.string());
    CHECK(e.field() == "volume.file");
    CHECK(e.value() == "nowhere_2x2x2_uint8.raw");
    for (const fs::path& dir : {root, d1, d2, dvrx::projectDataDir()})
        CHECK_THAT(e.reason(), Catch::Contains(dir.string()));
    CHECK_THAT(e.reason(), Catch::Contains("make data"));
    CHECK_THAT(e.reason(), Catch::Contains("DVRX_DATA"));
    // An absolute path that does not exist is the reader's error, naming the file itself.
    const dvrx::InputError abs =
        catchInputError([&] { dvrx::parseScene(rawScene((d1 / "x.raw").string()), scene); });
    CHECK_THAT(abs.message(), Catch::Contains((d1 / "x.raw").string()));
    fs::remove_all(root);
}

TEST_CASE("data path: the scenes name their data files by plain name", "[io][data]") {
    int files = 0;
    for (const auto& entry : fs::directory_iterator(dvrx::test::sourceDir() / "scenes")) {
        if (entry.path().extension() != ".json")
            continue;
        const json j = json::parse(dvrx::test::readText(entry.path()));
        if (!j["volume"].contains("file"))
            continue;
        const std::string file = j["volume"]["file"].get<std::string>();
        INFO(entry.path().filename().string() << ": " << file);
        CHECK(fs::path(file).filename() == fs::path(file)); // no folder: found through the path
        ++files;
        // Every file a scene names is in the manifest of `make data`.
        CHECK_THAT(dvrx::test::readText(dvrx::test::sourceDir() / "data" / "MANIFEST.json"),
                   Catch::Contains("\"file\": \"" + file + "\""));
    }
    CHECK(files >= 17);
}
