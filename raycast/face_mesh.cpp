#include "raycast/face_mesh.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include <embree3/rtcore.h>

#include "core/cell_count.h"
#include "core/error.h"
#include "core/ray_box.h"
#include "raycast/embree_support.h"

namespace dvrx::raycast {
namespace {

/// Our context: the hit list travels with the ray into the filter function.
struct FaceContext {
    RTCIntersectContext embree; ///< must come first
    std::vector<uint32_t>* hits = nullptr;
    const int64_t* faces = nullptr; ///< quads per axis
    glm::ivec3 dims{0};
};

constexpr uint32_t kAxisShift = 28;

/// Record the hit's plane and reject it, so that Embree goes on to the next face.
void recordAndReject(const RTCFilterFunctionNArguments* args) {
    auto* ctx = reinterpret_cast<FaceContext*>(args->context);
    for (unsigned i = 0; i < args->N; ++i) {
        if (args->valid[i] != -1)
            continue;
        int64_t p = RTCHitN_primID(args->hit, args->N, i);
        const glm::ivec3 n = ctx->dims;
        uint32_t code;
        if (p < ctx->faces[0]) {
            code = uint32_t(p % n.x); // x faces: i + nx·(j + (ny−1)·k)
        } else if ((p -= ctx->faces[0]) < ctx->faces[1]) {
            code = (1u << kAxisShift) | uint32_t((p / (n.x - 1)) % n.y);
        } else {
            p -= ctx->faces[1];
            code = (2u << kAxisShift) | uint32_t(p / (int64_t(n.x - 1) * (n.y - 1)));
        }
        ctx->hits->push_back(code);
        args->valid[i] = 0;
    }
}

} // namespace

FaceMesh::FaceMesh(const Grid& grid) : m_grid(grid), m_box(grid) {
    if (grid.cellCount() > kFaceMeshMaxCells)
        throw InputError("", "--traversal", "embree-faces",
                         "the face-mesh traversal is for validation on small volumes: " +
                             std::to_string(grid.cellCount()) + " cells is more than " +
                             std::to_string(kFaceMeshMaxCells) + " (64^3); use cell-walk");
    const auto start = std::chrono::steady_clock::now();
    m_device = newEmbreeDevice();
    const glm::ivec3 n = grid.dims();
    const glm::dvec3 s = grid.spacing();
    m_faces[0] = int64_t(n.x) * (n.y - 1) * (n.z - 1);
    m_faces[1] = int64_t(n.x - 1) * n.y * (n.z - 1);
    m_faces[2] = int64_t(n.x - 1) * (n.y - 1) * n.z;
    m_quads = m_faces[0] + m_faces[1] + m_faces[2];

    // Vertices relative to the grid origin (SPEC §4 Precision): one copy of the grid's vertices
    // per face axis, so that each axis' outermost faces can reach a little beyond the box in
    // their own plane. A float32 ray exactly on the box boundary (a pixel centre on the
    // outer face or edge) would otherwise slip past the mesh's open border, where no
    // neighbouring quad shares the edge; the exact clip still decides what is inside.
    RTCGeometry geom = rtcNewGeometry(m_device, RTC_GEOMETRY_TYPE_QUAD);
    const size_t nv = size_t(grid.vertexCount());
    // Mesh vertices are numbered over the whole lattice (no values are read: a region grid's
    // stored box does not matter here).
    auto lattice = [&](int i, int j, int k) {
        return size_t(i) + size_t(n.x) * (size_t(j) + size_t(n.y) * size_t(k));
    };
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * nv));
    for (int axis = 0; axis < 3; ++axis)
        for (int k = 0; k < n.z; ++k)
            for (int j = 0; j < n.y; ++j)
                for (int i = 0; i < n.x; ++i) {
                    const glm::ivec3 ijk(i, j, k);
                    float* p = v + 3 * (size_t(axis) * nv + lattice(i, j, k));
                    for (int b = 0; b < 3; ++b) {
                        double x = ijk[b] * s[b];
                        if (b != axis && ijk[b] == 0)
                            x -= 0.01 * s[b];
                        else if (b != axis && ijk[b] == n[b] - 1)
                            x += 0.01 * s[b];
                        p[b] = float(x);
                    }
                }
    auto* q = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(uint32_t), size_t(m_quads)));
    int block = 0;
    auto vid = [&](int i, int j, int k) { return uint32_t(size_t(block) * nv + lattice(i, j, k)); };
    auto quad = [&](uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
        q[0] = a, q[1] = b, q[2] = c, q[3] = d;
        q += 4;
    };
    block = 0;
    for (int k = 0; k < n.z - 1; ++k)
        for (int j = 0; j < n.y - 1; ++j)
            for (int i = 0; i < n.x; ++i)
                quad(vid(i, j, k), vid(i, j + 1, k), vid(i, j + 1, k + 1), vid(i, j, k + 1));
    block = 1;
    for (int k = 0; k < n.z - 1; ++k)
        for (int j = 0; j < n.y; ++j)
            for (int i = 0; i < n.x - 1; ++i)
                quad(vid(i, j, k), vid(i + 1, j, k), vid(i + 1, j, k + 1), vid(i, j, k + 1));
    block = 2;
    for (int k = 0; k < n.z; ++k)
        for (int j = 0; j < n.y - 1; ++j)
            for (int i = 0; i < n.x - 1; ++i)
                quad(vid(i, j, k), vid(i + 1, j, k), vid(i + 1, j + 1, k), vid(i, j + 1, k));
    rtcSetGeometryIntersectFilterFunction(geom, recordAndReject);
    rtcCommitGeometry(geom);
    m_scene = rtcNewScene(m_device);
    rtcSetSceneFlags(m_scene, RTC_SCENE_FLAG_ROBUST);
    rtcAttachGeometry(m_scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(m_scene);
    m_buildMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

FaceMesh::~FaceMesh() {
    if (m_scene)
        rtcReleaseScene(m_scene);
    if (m_device)
        rtcReleaseDevice(m_device);
}

bool FaceMesh::boundaries(glm::dvec3 o, glm::dvec3 d, FaceScratch& scratch) const {
    scratch.bounds.clear();
    RayChord chord;
    if (!m_box.clip(o, d, chord))
        return false;
    const double t0 = chord.t0, t1 = chord.t1, eps = chord.eps;

    // Collect every face hit along the ray.
    scratch.hits.clear();
    FaceContext ctx;
    rtcInitIntersectContext(&ctx.embree);
    ctx.hits = &scratch.hits;
    ctx.faces = m_faces;
    ctx.dims = m_grid.dims();
    RTCRayHit rh = embreeRayHit(o, d, 0.0f, std::numeric_limits<float>::infinity());
    rtcIntersect1(m_scene, &ctx.embree, &rh);

    // Planes, not quads: duplicates (shared edges, vertices, both triangles) collapse here.
    std::sort(scratch.hits.begin(), scratch.hits.end());
    scratch.hits.erase(std::unique(scratch.hits.begin(), scratch.hits.end()), scratch.hits.end());
    std::vector<double>& b = scratch.bounds;
    for (uint32_t code : scratch.hits) {
        const int axis = int(code >> kAxisShift), index = int(code & ((1u << kAxisShift) - 1));
        if (d[axis] == 0.0 || index < 1 || index > m_grid.dims()[axis] - 2)
            continue; // parallel faces and the box's own faces
        b.push_back(planeCrossingT(m_grid, o, d, axis, index));
    }
    std::sort(b.begin(), b.end());
    // Merge with the walk's rule: within eps of the previous boundary is that boundary.
    size_t kept = 0;
    double last = t0;
    for (double t : b) {
        if (t <= last + eps)
            continue;
        if (t >= t1 - eps)
            break;
        b[kept++] = t;
        last = t;
    }
    b.resize(kept);
    b.insert(b.begin(), t0);
    b.push_back(t1);
    return true;
}

FaceMeshWalk::FaceMeshWalk(const FaceMesh& mesh, const Grid& grid, glm::dvec3 originRel,
                           glm::dvec3 dir, FaceScratch& scratch)
    : m_grid(grid), m_o(originRel), m_d(dir), m_bounds(&scratch.bounds) {
    m_hit = mesh.boundaries(originRel, dir, scratch);
}

bool FaceMeshWalk::next(WalkStep& step) {
    if (!m_hit || m_index + 1 >= m_bounds->size())
        return false;
    const double tIn = (*m_bounds)[m_index], tOut = (*m_bounds)[m_index + 1];
    ++m_index;
    const glm::ivec3 cell = m_grid.cellContaining(m_o + m_d * (0.5 * (tIn + tOut)));
    const glm::dvec3 inv = 1.0 / m_grid.spacing();
    auto local = [&](double t) {
        return glm::clamp((m_o + m_d * t) * inv - glm::dvec3(cell), glm::dvec3(0.0),
                          glm::dvec3(1.0));
    };
    step.kind = WalkStep::Kind::Cell;
    step.cell = cell;
    step.tIn = tIn;
    step.tOut = tOut;
    step.cells = 1;
    step.tLastIn = tIn;
    step.localIn = local(tIn);
    step.localOut = local(tOut);
    return true;
}

} // namespace dvrx::raycast
