#pragma once
/// \file contribution.h
/// The contribution factor of SPEC §6: per cell, w = T_before·α_k summed over all pixels — a 3D
/// field per algorithm, written as a volume file that dvrx reads back (NRRD with a hand-written
/// header), and its isosurface as a glTF 2.0 binary mesh. The same per colour channel (the
/// paper's §8.3: "a finite amount of color change ... as a separate red, green, blue value"):
/// w_c = T_before·C_k,c summed over all pixels, one volume per channel.
///
/// Spaces: the field lives at cell centres, so the volume has the grid's cell dims, its spacing,
/// and its origin moved by half a spacing (origin + s/2): sample (i, j, k) is cell (i, j, k).

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"

namespace dvrx::crossval {

struct ContributionVolume {
    glm::ivec3 dims{0}; ///< the grid's cell dims
    glm::dvec3 spacing{1.0};
    glm::dvec3 origin{0.0}; ///< world position of cell (0,0,0)'s centre
    std::vector<float> w;   ///< x fastest, one per cell id (SPEC §1 order)
};

/// Wrap per-cell sums (one per cell id of `grid`) as a cell-centred volume.
ContributionVolume makeContributionVolume(const Grid& grid, const std::vector<double>& perCell);

/// Write as NRRD (float, little-endian, raw, "space directions"/"space origin" so that
/// spacing and origin survive), atomically. `keyValues` become NRRD key/value lines
/// ("dvrx_algorithm:=ray-face-data"); `field` says what the samples are, in the header's comment
/// line. Throws InputError (field "--contribution") on failure.
void writeContributionNrrd(
    const ContributionVolume& volume, const std::filesystem::path& path,
    const std::map<std::string, std::string>& keyValues = {},
    const std::string& field = "per cell, w = T_before*alpha_k summed over pixels");

/// The colour channels of the contribution factor (SPEC §6, the paper's §8.3 item 3): "R", "G",
/// "B", in SegmentStreams::contributionColorVolume's channel order.
inline constexpr const char* kContributionChannels[3] = {"R", "G", "B"};

/// A triangle mesh in world coordinates.
struct TriangleMesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals; ///< unit, pointing towards lower values
    std::vector<uint32_t> indices;  ///< three per triangle, counter-clockwise seen from outside
};

/// The isosurface {w = iso} of the trilinear-free (piecewise linear) field by marching
/// tetrahedra: every cube of 8 neighbouring samples is cut into 6 tetrahedra around its main
/// diagonal, so neighbouring cubes share their face diagonals and the mesh has no cracks.
/// Vertices on shared edges are shared.
TriangleMesh isosurface(const ContributionVolume& volume, double iso);

} // namespace dvrx::crossval
