// OutputSet (io/output_set.h): a run's outputs staged under temporary names and renamed together;
// nothing partial on an error or a cancel, previous outputs intact until the commit, a previous
// report folder replaced whole, any other folder merged into, a file inside a staged folder kept.

#include <catch2/catch.hpp>

#include <optional>
#include <string>

#include "core/render_harness.h"
#include "io/output_set.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using dvrx::OutputSet;
using dvrx::test::readText;
using dvrx::test::writeText;

namespace {

/// Names under `dir` holding ".tmp-".
int temporaries(const fs::path& dir) {
    int n = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir))
        n += e.path().filename().string().find(".tmp-") != std::string::npos ? 1 : 0;
    return n;
}

} // namespace

TEST_CASE("output set: files appear only at commit, under their names", "[io][outputs]") {
    const fs::path dir = dvrx::test::scratchDir("outputs-files");
    writeText(dir / "a.exr", "old a");
    {
        OutputSet set;
        const fs::path ta = set.file(dir / "a.exr"), tb = set.file(dir / "b.png");
        CHECK(ta.parent_path() == dir);
        CHECK(ta.filename().string().rfind(".tmp-", 0) == 0);
        CHECK(ta.filename().string().ends_with("-a.exr"));
        writeText(ta, "new a");
        writeText(tb, "new b");
        CHECK(readText(dir / "a.exr") == "old a"); // not yet
        CHECK_FALSE(fs::exists(dir / "b.png"));
        CHECK(set.finalPathOf(tb) == dir / "b.png");
        set.commit();
    }
    CHECK(readText(dir / "a.exr") == "new a");
    CHECK(readText(dir / "b.png") == "new b");
    CHECK(temporaries(dir) == 0);
    fs::remove_all(dir);
}

TEST_CASE("output set: an error or a cancel leaves the previous outputs and no temporary",
          "[io][outputs]") {
    const fs::path dir = dvrx::test::scratchDir("outputs-cancel");
    writeText(dir / "a.exr", "old a");
    fs::create_directories(dir / "rep");
    writeText(dir / "rep" / "index.html", "old page");
    // An exception before commit: the destructor removes what was staged.
    try {
        OutputSet set;
        writeText(set.file(dir / "a.exr"), "half");
        writeText(set.folder(dir / "rep") / "index.html", "half a page");
        throw std::runtime_error("disk full");
    } catch (const std::runtime_error&) {
    }
    CHECK(readText(dir / "a.exr") == "old a");
    CHECK(readText(dir / "rep" / "index.html") == "old page");
    CHECK(temporaries(dir) == 0);

    // A cancelled token: the next file throws Cancelled, and so does commit, renaming nothing.
    dvrx::CancelToken token;
    {
        OutputSet set(&token);
        writeText(set.file(dir / "a.exr"), "new a");
        token.cancel();
        CHECK_THROWS_AS(set.file(dir / "b.png"), dvrx::Cancelled);
        CHECK_THROWS_AS(set.commit(), dvrx::Cancelled);
    }
    CHECK(readText(dir / "a.exr") == "old a");
    CHECK_FALSE(fs::exists(dir / "b.png"));
    CHECK(temporaries(dir) == 0);
    fs::remove_all(dir);
}

TEST_CASE("output set: a previous report folder is replaced whole, another folder merged into",
          "[io][outputs]") {
    const fs::path dir = dvrx::test::scratchDir("outputs-folders");
    // A previous report: replaced whole (its stale file goes), and only at commit.
    fs::create_directories(dir / "rep");
    writeText(dir / "rep" / "index.html", "old page");
    writeText(dir / "rep" / "stale.png", "old picture");
    // A folder that is not a report (a sub-folder): what it holds is kept.
    fs::create_directories(dir / "mine" / "keep");
    writeText(dir / "mine" / "notes.txt", "mine");
    {
        OutputSet set;
        const fs::path rep = set.folder(dir / "rep/"); // a trailing separator names the folder
        const fs::path mine = set.folder(dir / "mine");
        CHECK(rep.parent_path() == dir);
        CHECK(fs::is_directory(rep));
        writeText(rep / "index.html", "new page");
        writeText(mine / "index.html", "new page");
        CHECK(set.finalPathOf(rep / "index.html") == dir / "rep" / "index.html");
        CHECK(readText(dir / "rep" / "index.html") == "old page");
        set.commit();
    }
    CHECK(readText(dir / "rep" / "index.html") == "new page");
    CHECK_FALSE(fs::exists(dir / "rep" / "stale.png"));
    CHECK(readText(dir / "mine" / "index.html") == "new page");
    CHECK(readText(dir / "mine" / "notes.txt") == "mine");
    CHECK(fs::is_directory(dir / "mine" / "keep"));
    CHECK(temporaries(dir) == 0);
    // A new folder with its parents.
    {
        OutputSet set;
        writeText(set.folder(dir / "x" / "y" / "rep") / "index.html", "page");
        set.commit();
    }
    CHECK(readText(dir / "x" / "y" / "rep" / "index.html") == "page");
    fs::remove_all(dir);
}

TEST_CASE("output set: a file inside a staged folder survives the replacement of that folder",
          "[io][outputs]") {
    // make paper writes compare.exr into its report folder: staged before or after the folder.
    const fs::path dir = dvrx::test::scratchDir("outputs-inside");
    for (const bool fileFirst : {true, false}) {
        INFO("file staged " << (fileFirst ? "before" : "after") << " the folder");
        fs::create_directories(dir / "fig");
        writeText(dir / "fig" / "index.html", "old page");
        writeText(dir / "fig" / "compare.exr", "old exr");
        OutputSet set;
        std::optional<fs::path> exr, folder;
        if (fileFirst)
            exr = set.file(dir / "fig" / "compare.exr");
        folder = set.folder(dir / "fig");
        if (!fileFirst)
            exr = set.file(dir / "fig" / "compare.exr");
        writeText(*exr, "new exr");
        writeText(*folder / "index.html", "new page");
        set.commit();
        CHECK(readText(dir / "fig" / "compare.exr") == "new exr");
        CHECK(readText(dir / "fig" / "index.html") == "new page");
        CHECK(temporaries(dir) == 0);
    }
    fs::remove_all(dir);
}

TEST_CASE("output set: the working folder is never replaced, only written into", "[io][outputs]") {
    const fs::path dir = dvrx::test::scratchDir("outputs-cwd");
    writeText(dir / "index.html", "old page");
    writeText(dir / "other.txt", "keep me");
    const fs::path before = fs::current_path();
    fs::current_path(dir);
    {
        OutputSet set;
        writeText(set.folder(".") / "index.html", "new page");
        set.commit();
    }
    fs::current_path(before);
    CHECK(readText(dir / "index.html") == "new page");
    CHECK(readText(dir / "other.txt") == "keep me");
    CHECK(temporaries(dir) == 0);
    fs::remove_all(dir);
}
