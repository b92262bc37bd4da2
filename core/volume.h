#pragma once
/// \file volume.h
/// What a renderer reads of a scene: the grid and the transfer function. A view: the caller owns
/// both and keeps them alive for the render (io/scene.h's Scene::volume() makes one).

#include "core/grid.h"
#include "core/transfer_function.h"

namespace dvrx {

struct Volume {
    const Grid& grid;
    const TransferFunction& tf;
};

} // namespace dvrx
