#include "crossval/contribution.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "core/error.h"
#include "core/layered_image.h"
#include "io/exr.h"

namespace dvrx::crossval {

namespace fs = std::filesystem;

ContributionVolume makeContributionVolume(const Grid& grid, const std::vector<double>& perCell) {
    DVRX_CHECK_EQ(int64_t(perCell.size()), grid.cellCount());
    ContributionVolume v;
    v.dims = grid.cellDims();
    v.spacing = grid.spacing();
    v.origin = grid.origin() + 0.5 * grid.spacing();
    v.w.resize(perCell.size());
    for (size_t i = 0; i < perCell.size(); ++i)
        v.w[i] = float(perCell[i]);
    return v;
}

namespace {
std::string exactNum(double x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
}
} // namespace

void writeContributionNrrd(const ContributionVolume& volume, const fs::path& path,
                           const std::map<std::string, std::string>& keyValues,
                           const std::string& field) {
    // The header, then the raw little-endian float32 samples (x fastest) right after the blank
    // line that ends it: an attached-data NRRD.
    std::ostringstream h;
    h << "NRRD0005\n"
      << "# dvrx contribution factor: " << field << "\n"
      << "type: float\n"
      << "dimension: 3\n"
      << "space: 3D-right-handed\n"
      << "sizes: " << volume.dims.x << " " << volume.dims.y << " " << volume.dims.z << "\n"
      << "space directions: (" << exactNum(volume.spacing.x) << ",0,0) (0,"
      << exactNum(volume.spacing.y) << ",0) (0,0," << exactNum(volume.spacing.z) << ")\n"
      << "space origin: (" << exactNum(volume.origin.x) << "," << exactNum(volume.origin.y) << ","
      << exactNum(volume.origin.z) << ")\n"
      << "kinds: space space space\n"
      << "endian: little\n"
      << "encoding: raw\n";
    for (const auto& [k, v] : keyValues) {
        std::string value = v;
        for (char& c : value)
            if (c == '\n')
                c = ' ';
        h << k << ":=" << value << "\n";
    }
    h << "\n";
    const std::string header = h.str();
    static_assert(sizeof(float) == 4);
    writeFileAtomically(path, [&](const fs::path& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        if (!f)
            throw InputError("", "--contribution", path.string(), "cannot create the file");
        f.write(header.data(), std::streamsize(header.size()));
        // x86 and ARM are little-endian; anything else would need a byte swap here.
        f.write(reinterpret_cast<const char*>(volume.w.data()),
                std::streamsize(volume.w.size() * sizeof(float)));
        if (!f)
            throw InputError("", "--contribution", path.string(), "write failed");
    });
}

namespace {

/// The 6 tetrahedra of a cube around its diagonal 0–7 (corners c[ix + 2·iy + 4·iz]).
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 3, 2, 7}, {0, 2, 6, 7},
                             {0, 6, 4, 7}, {0, 4, 5, 7}, {0, 5, 1, 7}};

struct Builder {
    const ContributionVolume& vol;
    double iso;
    TriangleMesh mesh;
    std::unordered_map<uint64_t, uint32_t> edgeVertex;

    double value(glm::ivec3 p) const {
        return vol
            .w[size_t(p.x) + size_t(vol.dims.x) * (size_t(p.y) + size_t(vol.dims.y) * size_t(p.z))];
    }
    uint64_t index(glm::ivec3 p) const {
        return uint64_t(p.x) +
               uint64_t(vol.dims.x) * (uint64_t(p.y) + uint64_t(vol.dims.y) * uint64_t(p.z));
    }
    /// Central-difference gradient at a sample (one-sided at the border), world units.
    glm::dvec3 gradient(glm::ivec3 p) const {
        glm::dvec3 g(0.0);
        for (int a = 0; a < 3; ++a) {
            glm::ivec3 lo = p, hi = p;
            lo[a] = std::max(0, p[a] - 1);
            hi[a] = std::min(vol.dims[a] - 1, p[a] + 1);
            if (hi[a] > lo[a])
                g[a] = (value(hi) - value(lo)) / (double(hi[a] - lo[a]) * vol.spacing[a]);
        }
        return g;
    }
    /// The vertex where the surface crosses the edge p–q (shared between tetrahedra).
    uint32_t vertex(glm::ivec3 p, glm::ivec3 q) {
        uint64_t a = index(p), b = index(q);
        if (a > b) {
            std::swap(a, b);
            std::swap(p, q);
        }
        const uint64_t n = uint64_t(vol.dims.x) * uint64_t(vol.dims.y) * uint64_t(vol.dims.z);
        const uint64_t key = a * n + b;
        const auto it = edgeVertex.find(key);
        if (it != edgeVertex.end())
            return it->second;
        const double vp = value(p), vq = value(q);
        const double t = vq != vp ? std::clamp((iso - vp) / (vq - vp), 0.0, 1.0) : 0.5;
        const glm::dvec3 wp = vol.origin + glm::dvec3(p) * vol.spacing;
        const glm::dvec3 wq = vol.origin + glm::dvec3(q) * vol.spacing;
        glm::dvec3 nrm = -((1.0 - t) * gradient(p) + t * gradient(q));
        const double len = glm::length(nrm);
        nrm = len > 0 ? nrm / len : glm::dvec3(0, 0, 1);
        const uint32_t id = uint32_t(mesh.positions.size());
        mesh.positions.emplace_back(glm::vec3(wp + t * (wq - wp)));
        mesh.normals.emplace_back(glm::vec3(nrm));
        edgeVertex.emplace(key, id);
        return id;
    }
    glm::dvec3 world(glm::ivec3 p) const { return vol.origin + glm::dvec3(p) * vol.spacing; }
    /// One triangle on the edges e0, e1, e2 (pairs of samples), wound counter-clockwise seen
    /// from the side `outward` points to. The winding is decided on the edges' midpoints, which
    /// never coincide, so triangles that degenerate (a sample exactly at `iso`) still get the
    /// orientation their neighbours expect and the mesh stays closed.
    void triangle(const std::array<std::pair<glm::ivec3, glm::ivec3>, 3>& e, glm::dvec3 outward) {
        uint32_t id[3];
        glm::dvec3 mid[3];
        for (int k = 0; k < 3; ++k) {
            id[k] = vertex(e[size_t(k)].first, e[size_t(k)].second);
            mid[k] = 0.5 * (world(e[size_t(k)].first) + world(e[size_t(k)].second));
        }
        if (glm::dot(glm::cross(mid[1] - mid[0], mid[2] - mid[0]), outward) < 0)
            std::swap(id[1], id[2]);
        mesh.indices.insert(mesh.indices.end(), {id[0], id[1], id[2]});
    }
    void tetrahedron(const std::array<glm::ivec3, 4>& p) {
        int in[4], out[4], ni = 0, no = 0;
        for (int k = 0; k < 4; ++k) {
            if (value(p[size_t(k)]) >= iso)
                in[ni++] = k;
            else
                out[no++] = k;
        }
        if (ni == 0 || ni == 4)
            return;
        auto P = [&](int k) { return p[size_t(k)]; };
        // Outward: from the inside samples (w ≥ iso) towards the outside ones.
        glm::dvec3 cin(0.0), cout(0.0);
        for (int k = 0; k < ni; ++k)
            cin += world(P(in[k])) / double(ni);
        for (int k = 0; k < no; ++k)
            cout += world(P(out[k])) / double(no);
        const glm::dvec3 outward = cout - cin;
        if (ni == 1 || ni == 3) {
            const int lone = ni == 1 ? in[0] : out[0];
            const int* others = ni == 1 ? out : in;
            triangle({{{P(lone), P(others[0])}, {P(lone), P(others[1])}, {P(lone), P(others[2])}}},
                     outward);
            return;
        }
        // Two in, two out: a quad whose corners run around in0-out0, in0-out1, in1-out1,
        // in1-out0.
        const std::pair<glm::ivec3, glm::ivec3> e00{P(in[0]), P(out[0])}, e01{P(in[0]), P(out[1])},
            e11{P(in[1]), P(out[1])}, e10{P(in[1]), P(out[0])};
        triangle({{e00, e01, e11}}, outward);
        triangle({{e00, e11, e10}}, outward);
    }
};

} // namespace

TriangleMesh isosurface(const ContributionVolume& volume, double iso) {
    Builder b{volume, iso, {}, {}};
    const glm::ivec3 d = volume.dims;
    for (int z = 0; z + 1 < d.z; ++z)
        for (int y = 0; y + 1 < d.y; ++y)
            for (int x = 0; x + 1 < d.x; ++x)
                for (const auto& tet : kTets) {
                    std::array<glm::ivec3, 4> p;
                    for (int k = 0; k < 4; ++k) {
                        const int c = tet[k];
                        p[size_t(k)] =
                            glm::ivec3(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1));
                    }
                    b.tetrahedron(p);
                }
    return std::move(b.mesh);
}

} // namespace dvrx::crossval
