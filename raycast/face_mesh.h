#pragma once
/// \file face_mesh.h
/// `--traversal embree-faces`: an independent traversal to validate the cell walk (internal to
/// raycast/). Every cell face of the grid is a quad of one Embree quad mesh; a ray collects
/// *all* its hits through an intersection filter that records each hit and rejects it, so the
/// BVH traversal goes on to the next. A hit on a shared edge or vertex is reported by several
/// quads (and by both triangles of a quad): hits are identified by their plane (axis, index),
/// whose float64 crossing t is recomputed exactly, then sorted and merged with the same tie
/// tolerance as the walk. Faces parallel to the ray are never crossed and are ignored.
///
/// Limited to kFaceMeshMaxCells cells (about 0.8 M quads, 13 MB): above, FaceMesh throws
/// InputError("", "--traversal", "embree-faces", reason).

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/grid.h"
#include "raycast/cell_walk.h"

typedef struct RTCDeviceTy* RTCDevice;
typedef struct RTCSceneTy* RTCScene;

namespace dvrx::raycast {

inline constexpr int64_t kFaceMeshMaxCells = 64 * 64 * 64;

/// Per-thread buffers of the face traversal (reused; no allocation per ray once warm).
struct FaceScratch {
    std::vector<uint32_t> hits; ///< plane codes (axis << 28 | index) of the recorded hits
    std::vector<double> bounds; ///< merged cell boundaries t0 < … < t1 of the ray
};

class FaceMesh {
public:
    explicit FaceMesh(const Grid& grid);
    ~FaceMesh();
    FaceMesh(const FaceMesh&) = delete;
    FaceMesh& operator=(const FaceMesh&) = delete;

    /// Fill scratch.bounds with the ray's cell boundaries (box entry, merged interior face
    /// crossings, box exit). False when the ray misses the box or only touches it.
    bool boundaries(glm::dvec3 originRel, glm::dvec3 dir, FaceScratch& scratch) const;

    double buildMs() const { return m_buildMs; }
    int64_t quadCount() const { return m_quads; }

private:
    const Grid& m_grid;
    WalkBox m_box;
    RTCDevice m_device = nullptr;
    RTCScene m_scene = nullptr;
    int64_t m_quads = 0;
    int64_t m_faces[3] = {0, 0, 0}; ///< quads per axis, in mesh order x, y, z
    double m_buildMs = 0;
};

/// The same iterator contract as CellWalk (cell_walk.h), over the face-mesh boundaries; it
/// never skips (setSkipping is a no-op).
class FaceMeshWalk {
public:
    FaceMeshWalk(const FaceMesh& mesh, const Grid& grid, glm::dvec3 originRel, glm::dvec3 dir,
                 FaceScratch& scratch);
    bool hit() const { return m_hit; }
    double tEntry() const { return m_hit ? m_bounds->front() : 0.0; }
    double tExit() const { return m_hit ? m_bounds->back() : 0.0; }
    void setSkipping(bool) {}
    bool next(WalkStep& step);
    int64_t queries() const { return m_hit ? 1 : 0; }

private:
    const Grid& m_grid;
    glm::dvec3 m_o, m_d;
    const std::vector<double>* m_bounds;
    size_t m_index = 0;
    bool m_hit = false;
};

} // namespace dvrx::raycast
