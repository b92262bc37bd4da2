// Inputs the fuzz targets (fuzz/, docs/testing.md) found to break a parser, inlined byte for
// byte, each with what the parser must do now. Run in the ASan+UBSan build with leak checking,
// so a leak or overflow that comes back fails here too.

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "core/error.h"
#include "core/transfer_function.h"
#include "io/volume_io.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;

namespace {

/// Write `bytes` as `name` in a fresh folder and load it with the fuzz targets' limits.
dvrx::InputError loadError(const std::string& name, const std::string& bytes) {
    const fs::path dir = dvrx::test::scratchDir("fuzz-regression");
    dvrx::test::writeText(dir / name, bytes);
    dvrx::VolumeFileRequest request;
    request.file = dir / name;
    request.limits.maxVoxels = int64_t(1) << 20;
    try {
        (void)dvrx::loadVolumeFile(request);
    } catch (const dvrx::InputError& e) {
        fs::remove_all(dir);
        return e;
    }
    fs::remove_all(dir);
    FAIL("the input loaded; an InputError was expected");
    return dvrx::InputError("", "", "", "");
}

} // namespace

TEST_CASE("fuzz nrrd: a header of NRRD without the NRRD000x magic is refused before teem reads it",
          "[io][io][fuzz]") {
    // nrrd_fuzz, leak-967ead02 minimized: teem took the file for another of its formats and
    // leaked an airArray (88 + 8192 bytes) when that failed.
    const std::string input("NRRD-pi\xff\xff\xff\x1fp\n\n\x1f\x8b\x08\x00"
                            "ers\x00xu\xaa\xb2\x00\x02\x00\x00\x02\x00\x00",
                            33);
    const dvrx::InputError e = loadError("input.nrrd", input);
    CHECK(e.file().find("input.nrrd") != std::string::npos);
    CHECK_THAT(e.reason(), Catch::Matchers::Contains("NRRD000x magic"));
    // A plain-text table of numbers is one of teem's formats, not NRRD.
    CHECK_THAT(loadError("table.nrrd", "NRRD 1 2 3\n4 5 6\n").reason(),
               Catch::Matchers::Contains("NRRD000x magic"));
}

TEST_CASE("fuzz nrrd: a first line longer than the NRRD000x magic is refused before teem reads it",
          "[io][io][fuzz]") {
    // nrrd_fuzz in CI (leak-3e9aaf9d): "NRRD0004nan" and a "type:" line; teem read it as one
    // of its other formats and leaked an airArray (88 + 4096 bytes) when that failed.
    const std::string input("NRRD0004nan\ntype: s@gned@NRRD0004\ntype: ucahdri\nmensioY");
    CHECK_THAT(loadError("input.nrrd", input).reason(),
               Catch::Matchers::Contains("NRRD000x magic"));
    CHECK_THAT(loadError("short.nrrd", "NRRD0004").reason(),
               Catch::Matchers::Contains("NRRD000x magic"));
    // CRLF after the magic is a NRRD header (teem reads it); the error is then about its fields.
    CHECK_THAT(loadError("crlf.nrrd", "NRRD0004\r\ntype: float\r\n").reason(),
               !Catch::Matchers::Contains("NRRD000x magic"));
}

TEST_CASE("fuzz nrrd: a per-axis field before the dimension is refused before teem reads it",
          "[io][io][fuzz]") {
    // nrrd_fuzz in CI: "centerings: 3" before the sizes; teem refused the header but leaked its
    // parse state (an airMop: 88 + 240 + 2 bytes) doing so, for "centers" and "kinds" too.
    const std::string input = std::string("NRRD0004\ntype: signed char\ncenterings: 3\nsizes: ") +
                              "\xd4" + "4 4 4\nspacings: 1 0.5 2\nencoding: raw\n\n" +
                              std::string(64, '\x03');
    const dvrx::InputError e = loadError("input.nrrd", input);
    CHECK(e.field() == "centerings");
    CHECK(e.value() == "3");
    CHECK_THAT(e.reason(), Catch::Matchers::Contains("before the \"dimension\" field"));
    for (const std::string field : {"centers: cell cell", "Kinds: domain domain", "sizes: 2 2"}) {
        const std::string header = "NRRD0004\ntype: uchar\n" + field + "\ndimension: 2\n\n";
        CHECK_THAT(loadError("order.nrrd", header).reason(),
                   Catch::Matchers::Contains("before the \"dimension\" field"));
    }
    // Comments and key/value pairs may come first, and field names are read in any case.
    const std::string fine = "NRRD0004\n# sizes: 9\nkinds:=x\ntype: uchar\nDimension: 3\n"
                             "sizes: 2 2 2\nencoding: raw\n\n12345678";
    const fs::path dir = dvrx::test::scratchDir("fuzz-regression-order");
    dvrx::test::writeText(dir / "fine.nrrd", fine);
    dvrx::VolumeFileRequest request;
    request.file = dir / "fine.nrrd";
    const dvrx::Grid grid = dvrx::loadVolumeFile(request);
    CHECK(grid.dims() == glm::ivec3(2, 2, 2));
}

TEST_CASE("fuzz nrrd: a field line teem would quote past its message buffer is refused",
          "[io][io][fuzz]") {
    // nrrd_fuzz (random seed): a 1008-byte line that is no field. teem formats "trouble parsing
    // NRRD field identifier from in \"<line>\"" into a 1025-byte buffer, and the process
    // aborted ("buffer overflow detected" in the release build, stack smashing under ASan);
    // a long bad "space" value did the same.
    const std::string head = "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\n";
    for (const std::string& line : {std::string(1008, 'a'), "space: " + std::string(1500, 'a'),
                                    std::string(901, 'x') + ": 1"}) {
        const dvrx::InputError e = loadError("long.nrrd", head + line + "\nencoding: raw\n\n");
        CHECK(e.field() == "header");
        CHECK_THAT(e.reason(), Catch::Matchers::Contains("field line of"));
    }
    // Comments and key/value pairs are never quoted: they may be longer.
    const std::string fine = head + "# " + std::string(3000, 'c') +
                             "\nnote:=" + std::string(3000, 'k') +
                             "\nendian: little\nencoding: raw\n\n" + std::string(32, '\0');
    const fs::path dir = dvrx::test::scratchDir("fuzz-regression-long");
    dvrx::test::writeText(dir / "fine.nrrd", fine);
    dvrx::VolumeFileRequest request;
    request.file = dir / "fine.nrrd";
    CHECK(dvrx::loadVolumeFile(request).dims() == glm::ivec3(2, 2, 2));
}

TEST_CASE("fuzz tf: control values beyond the float32 range are refused", "[io][tf][fuzz]") {
    // tf_fuzz: with points at ±1e308 a piece is wider than the double range, and evaluating
    // just below the upper point gave NaN (inf / inf); between them every value gave the
    // lower point's colour (x / inf = 0).
    using dvrx::TfPoint;
    using dvrx::TransferFunction;
    try {
        (void)TransferFunction::fromSigma({{-1e308, 0, 0, 0, 0}, {1e308, 1, 1, 1, 1}});
        FAIL("accepted");
    } catch (const dvrx::InputError& e) {
        CHECK(e.field() == "points[0]");
        CHECK(e.value() == "-1e+308");
    }
    CHECK_THROWS_AS(TransferFunction::fromAlpha({{0, 0, 0, 0, 0}, {1e39, 1, 1, 1, 0.5}}, 1.0),
                    dvrx::InputError);
    // The widest accepted TF interpolates properly everywhere.
    const double m = double(std::numeric_limits<float>::max());
    const TransferFunction tf = TransferFunction::fromSigma({{-m, 0, 0, 0, 0}, {m, 1, 1, 1, 2}});
    CHECK(tf(0.0).sigma == Approx(1.0));
    CHECK(tf(std::nextafter(m, 0.0)).sigma == Approx(2.0));
    CHECK(std::isfinite(tf(std::nextafter(m, 0.0)).r));
}

TEST_CASE("fuzz metaimage: compressed LOCAL data that is empty is refused without UB",
          "[io][io][fuzz]") {
    // metaimage_fuzz in CI (crash-ee63e978, UBSan): CompressedData = True and nothing after the
    // header; inflating the empty buffer passed its null data() to memcpy.
    const std::string header = "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\n"
                               "ElementType = MET_FLOAT\nCompressedData = True\n"
                               "CompressedDataSize = 53\nElementDataFile = LOCAL";
    for (const std::string& input : {header, header + "\n"}) {
        const dvrx::InputError e = loadError("input.mha", input);
        CHECK(e.file().find("input.mha") != std::string::npos);
    }
}
