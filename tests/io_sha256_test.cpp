// SHA-256 (io/sha256.h) against the FIPS 180-4 example vectors, padding boundaries, split
// updates and the raw_sha256 recorded in the ../shared/data sidecars.

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "io/sha256.h"
#include "io/volume_io.h"
#include "tests/test_support.h"

using namespace dvrx;

namespace {
std::string hashOf(const std::string& s) {
    return sha256Hex(s.data(), s.size());
}
} // namespace

TEST_CASE("sha256 matches the FIPS 180-4 example vectors", "[io][io][sha256]") {
    CHECK(hashOf("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
    CHECK(hashOf("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    CHECK(hashOf("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
          "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    CHECK(hashOf(std::string(1000000, 'a')) ==
          "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST_CASE("sha256 pads correctly around the 55/56/64-byte block boundaries", "[io][io][sha256]") {
    // Reference values from an independent implementation (Python hashlib).
    const std::pair<size_t, const char*> cases[] = {
        {55, "9f4390f8d30c2dd92ec9f095b65e2b9ae9b0a925a5258e241c9f1e910f734318"},
        {56, "b35439a4ac6f0948b6d6f9e3c6af0f5f590ce20f1bde7090ef7970686ec6738a"},
        {63, "7d3e74a05d7db15bce4ad9ec0658ea98e3f06eeecf16b4c6fff2da457ddc2f34"},
        {64, "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb"},
        {65, "635361c48bb9eab14198e76ea8ab7f1a41685d6ad62aa9146d301d4f17eb0ae0"},
        {119, "31eba51c313a5c08226adf18d4a359cfdfd8d2e816b13f4af952f7ea6584dcfb"},
        {120, "2f3d335432c70b580af0e8e1b3674a7c020d683aa5f73aaaedfdc55af904c21c"},
    };
    for (const auto& [n, want] : cases) {
        INFO("length " << n);
        CHECK(hashOf(std::string(n, 'a')) == want);
    }
}

TEST_CASE("sha256 gives the same digest however the input is split", "[io][io][sha256]") {
    std::string data;
    for (int r = 0; r < 7; ++r)
        for (int b = 0; b < 256; ++b)
            data += char(b);
    const std::string want = "a3652ad1f4cb62f8cec5a16bf51b158f2f538cbeaa72c8d647fcdac6b1cc6cfa";
    CHECK(hashOf(data) == want);
    for (size_t step : {1u, 3u, 63u, 64u, 65u, 127u, 1000u}) {
        INFO("chunk " << step);
        Sha256 h;
        for (size_t pos = 0; pos < data.size(); pos += step)
            h.update(data.data() + pos, std::min(step, data.size() - pos));
        CHECK(h.hexDigest() == want);
    }
    // hexDigest leaves the object ready for a new message.
    Sha256 h;
    h.update("abc", 3);
    (void)h.hexDigest();
    CHECK(h.hexDigest() == hashOf(""));
}

TEST_CASE("sha256 of every shared payload equals its sidecar's raw_sha256", "[io][io][sha256]") {
    const auto dir = dvrx::test::sharedData();
    if (dir.empty()) {
        WARN("../shared/data not found: skipped");
        return;
    }
    int checked = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        if (entry.path().extension() != ".json")
            continue;
        std::ifstream f(entry.path());
        const auto doc = nlohmann::json::parse(f);
        if (!doc.contains("raw_sha256") || !doc.contains("file"))
            continue;
        INFO(entry.path().string());
        // readFileBytes gunzips .raw.gz, so this is the hash of the uncompressed payload.
        const auto bytes = readFileBytes(dir / doc["file"].get<std::string>(), int64_t(1) << 30);
        CHECK(int64_t(bytes.size()) == doc["raw_bytes"].get<int64_t>());
        CHECK(sha256Hex(bytes.data(), bytes.size()) == doc["raw_sha256"].get<std::string>());
        ++checked;
    }
    CHECK(checked >= 10);
}
