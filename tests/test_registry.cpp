#include "tests/test_registry.h"

#include "renderers/renderers.h"

namespace dvrx::test {

const AlgorithmRegistry& testRegistry() {
    return builtAlgorithms(); // the dvrx command's registry
}

} // namespace dvrx::test
