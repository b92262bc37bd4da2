#pragma once
// Test helper for the tests that run real algorithms through the catalogue (renderers/ and
// above): the registry the dvrx command uses.

#include "core/algorithm.h"

namespace dvrx::test {

/// Every built algorithm (the ray caster's and the projector's), registered once.
const AlgorithmRegistry& testRegistry();

} // namespace dvrx::test
