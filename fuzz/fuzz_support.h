#pragma once
// Shared by the libFuzzer targets in fuzz/: a private scratch folder per fuzzing process, a
// file writer, and the small resource limits every target loads with.
//
// A target's contract: any input either loads or throws dvrx::InputError. Everything else —
// another exception, a crash, a sanitizer report, a hang, an allocation above libFuzzer's
// -rss_limit_mb — is a bug the fuzzer reports.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unistd.h>

#include "io/volume_io.h"

namespace dvrx::fuzz {

/// Small enough that no input can make a target allocate more than a few tens of MiB
/// (1 Mi samples: 4 MiB of float32 plus at most 8 MiB of float64 payload).
inline ResourceLimits smallLimits() {
    ResourceLimits l;
    l.maxVoxels = int64_t(1) << 20;
    l.maxPixels = int64_t(1) << 16;
    return l;
}

/// A folder of this process's own under $TMPDIR (or /tmp), created on first use and removed
/// at exit; files written there are overwritten by each input.
inline const std::filesystem::path& scratchDir() {
    static const std::filesystem::path dir = [] {
        const char* tmp = std::getenv("TMPDIR");
        std::filesystem::path p = std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
                                  ("dvrx-fuzz-" + std::to_string(::getpid()));
        std::filesystem::remove_all(p);
        std::filesystem::create_directories(p);
        static const std::filesystem::path removeAtExit = p;
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(removeAtExit, ec);
        });
        return p;
    }();
    return dir;
}

inline void writeFile(const std::filesystem::path& p, std::string_view bytes) {
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
}

inline std::string_view asText(const uint8_t* data, size_t size) {
    return {reinterpret_cast<const char*>(data), size};
}

/// Write the input to scratchDir()/name and load it as a volume file with small limits.
/// InputError is the expected outcome for most inputs and is swallowed.
void loadVolumeBytes(const std::string& name, std::string_view bytes);

} // namespace dvrx::fuzz
