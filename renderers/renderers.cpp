#include "renderers/renderers.h"

#include "projection/algorithms.h"
#include "raycast/algorithms.h"

namespace dvrx {

const AlgorithmRegistry& builtAlgorithms() {
    static const AlgorithmRegistry reg = [] {
        AlgorithmRegistry r;
        raycast::registerAlgorithms(r);
        projection::registerAlgorithms(r);
        return r;
    }();
    return reg;
}

} // namespace dvrx
