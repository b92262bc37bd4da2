#pragma once
// Catch2 helpers shared by test files (header-only: they use Catch2's macros).

#include <catch2/catch.hpp>

#include "core/error.h"

namespace dvrx::test {

/// Run `fn`, which must throw InputError, and return that error (the test fails otherwise).
template <class F> InputError catchInputError(F fn) {
    try {
        fn();
    } catch (const InputError& e) {
        return e;
    }
    FAIL("expected an InputError");
    return InputError("", "", "", "");
}

} // namespace dvrx::test
