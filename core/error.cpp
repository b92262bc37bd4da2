#include "core/error.h"

#include <cstdio>
#include <cstdlib>

namespace dvrx::detail {

void checkFailed(const char* file, int line, const std::string& what) {
    std::fprintf(stderr, "dvrx: internal error at %s:%d: %s\n", file, line, what.c_str());
    std::fflush(stderr);
    std::abort();
}

} // namespace dvrx::detail
