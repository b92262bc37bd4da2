#include <cstdio>

int main() {
    std::puts("dvrx " DVRX_VERSION);
    return 0;
}
