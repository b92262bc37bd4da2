#include "tests/test_support.h"

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace dvrx::test {

std::filesystem::path sourceDir() {
    return DVRX_SOURCE_DIR;
}

std::filesystem::path sharedData() {
    const char* env = std::getenv("DVRX_SHARED_DATA");
    std::filesystem::path p = env ? env : DVRX_SHARED_DATA;
    return std::filesystem::exists(p / "neghip_64x64x64_uint8.json") ? p : std::filesystem::path();
}
bool haveSharedData() {
    return !sharedData().empty();
}

namespace {
/// Scenes name their data files by plain name, found through DVRX_DATA (SPEC §9, io/data_path.h):
/// every test binary, and every dvrx it runs, finds ../shared/data there unless DVRX_DATA is set.
[[maybe_unused]] const bool g_dataPathSet = [] {
    if (!std::getenv("DVRX_DATA") && haveSharedData())
        ::setenv("DVRX_DATA", sharedData().c_str(), 0);
    return true;
}();
} // namespace

std::filesystem::path dvrxBinary() {
    return DVRX_BINARY;
}

std::filesystem::path scratchDir(const std::string& tag) {
    static std::atomic<int> counter{0};
    auto p =
        std::filesystem::temp_directory_path() /
        ("dvrx-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    return p;
}

void writeText(const std::filesystem::path& p, const std::string& text) {
    std::ofstream f(p, std::ios::binary);
    f << text;
}

std::string readText(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

CommandResult runDvrx(const std::string& args) {
    const auto dir = scratchDir("cmd");
    const auto outFile = dir / "stdout.txt", errFile = dir / "stderr.txt";
    const std::string cmd = "'" + dvrxBinary().string() + "' " + args + " >'" + outFile.string() +
                            "' 2>'" + errFile.string() + "' </dev/null";
    const int status = std::system(cmd.c_str());
    CommandResult r;
    r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = readText(outFile);
    r.err = readText(errFile);
    std::filesystem::remove_all(dir);
    return r;
}

Grid makeGrid(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 origin,
              const std::function<double(int, int, int)>& fn) {
    std::vector<float> v(size_t(dims.x) * dims.y * dims.z);
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i)
                v[size_t(i) + size_t(dims.x) * (size_t(j) + size_t(dims.y) * k)] =
                    float(fn(i, j, k));
    return Grid(dims, spacing, origin, std::move(v));
}

} // namespace dvrx::test
