#pragma once
/// \file mesh_glb.h
/// Triangle meshes (crossval::TriangleMesh: contribution isosurfaces) as glTF 2.0 binary.

#include <filesystem>
#include <string>

#include "crossval/contribution.h"

namespace dvrx::report {

using crossval::TriangleMesh;

/// Write a mesh as glTF 2.0 binary (.glb): POSITION (with min/max), NORMAL, indices; one
/// node. An empty mesh gives a valid file with an empty scene. Atomic; throws InputError
/// (field "--iso") on failure.
void writeMeshGlb(const TriangleMesh& mesh, const std::filesystem::path& path,
                  const std::string& name);

} // namespace dvrx::report
