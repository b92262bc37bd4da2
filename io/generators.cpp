#include "io/generators.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/json_text.h"
#include "io/sha256.h"

namespace dvrx {
namespace {

using nlohmann::json;

using text::num;
using text::shortDump;

std::string dimsText(glm::ivec3 d) {
    return "[" + std::to_string(d.x) + ", " + std::to_string(d.y) + ", " + std::to_string(d.z) +
           "]";
}

/// Reads the `params` object of one generator: rejects keys it does not know, and checks each
/// value's type and range, naming the field "<prefix>.params.<key>".
class ParamReader {
public:
    ParamReader(const json& params, const std::string& prefix, const std::string& generator,
                std::vector<std::string> allowed)
        : m_params(params), m_prefix(prefix + ".params"), m_generator(generator) {
        if (m_params.is_null())
            return;
        if (!m_params.is_object())
            throw InputError("", m_prefix, shortDump(m_params),
                             "generator parameters must be a JSON object");
        for (const auto& [key, value] : m_params.items()) {
            if (std::find(allowed.begin(), allowed.end(), key) != allowed.end())
                continue;
            std::string known;
            for (const auto& a : allowed)
                known += (known.empty() ? "" : ", ") + a;
            throw InputError("", m_prefix + "." + key, shortDump(value),
                             "unknown parameter of generator '" + m_generator + "'" +
                                 (known.empty() ? " (it takes none)" : " (known: " + known + ")"));
        }
    }

    /// A finite number, or `fallback` when the key is absent.
    double number(const std::string& key, double fallback) const {
        if (m_params.is_null() || !m_params.contains(key))
            return fallback;
        const json& v = m_params.at(key);
        if (!v.is_number())
            throw InputError("", field(key), shortDump(v), "must be a number");
        const double x = v.get<double>();
        if (!std::isfinite(x))
            throw InputError("", field(key), shortDump(v), "must be a finite number");
        return x;
    }

    /// A string, or `fallback` when the key is absent.
    std::string text(const std::string& key, const std::string& fallback) const {
        if (m_params.is_null() || !m_params.contains(key))
            return fallback;
        const json& v = m_params.at(key);
        if (!v.is_string())
            throw InputError("", field(key), shortDump(v), "must be a string");
        return v.get<std::string>();
    }

    std::string field(const std::string& key) const { return m_prefix + "." + key; }

private:
    const json& m_params;
    std::string m_prefix, m_generator;
};

/// The box of a grid and the mapping of a vertex to [−1, 1]³ (per axis, so an anisotropic box
/// stretches the pattern with it).
struct Box {
    glm::ivec3 dims;
    glm::dvec3 spacing, origin;
    glm::dvec3 world(int i, int j, int k) const { return origin + glm::dvec3(i, j, k) * spacing; }
    glm::dvec3 unit(int i, int j, int k) const {
        return {-1.0 + 2.0 * i / (dims.x - 1), -1.0 + 2.0 * j / (dims.y - 1),
                -1.0 + 2.0 * k / (dims.z - 1)};
    }
};

using VertexFunction = std::function<double(int, int, int)>;

std::vector<float> sampleAll(const Box& box, const VertexFunction& f) {
    std::vector<float> v(size_t(box.dims.x) * size_t(box.dims.y) * size_t(box.dims.z));
    size_t n = 0;
    for (int k = 0; k < box.dims.z; ++k)
        for (int j = 0; j < box.dims.y; ++j)
            for (int i = 0; i < box.dims.x; ++i)
                v[n++] = float(f(i, j, k));
    return v;
}

// --- orbital ----------------------------------------------------------------------------------
// ψ is a sum of signed Gaussian lobes placed like the Fe4S4 cubane cluster of HiPIP: four
// positive "iron" lobes on alternate corners of a cube and four weaker negative "sulfur" lobes,
// slightly further out, on the other corners; the value is |ψ|² scaled so the largest vertex
// value is 255 (like an 8-bit data set). docs/generators.md gives the constants.
struct Lobe {
    glm::dvec3 centre;
    double amplitude, width;
};

const std::vector<Lobe>& orbitalLobes() {
    static const std::vector<Lobe> lobes = [] {
        std::vector<Lobe> l;
        const double h = 0.32;     // half the cube edge, in [−1, 1]³ units
        const double hs = 1.2 * h; // sulfur sits further out
        for (int n = 0; n < 8; ++n) {
            const glm::dvec3 corner((n & 1) ? 1 : -1, (n & 2) ? 1 : -1, (n & 4) ? 1 : -1);
            const bool iron = corner.x * corner.y * corner.z > 0;
            if (iron)
                l.push_back({h * corner, 1.0, 0.20});
            else
                l.push_back({hs * corner, -0.75, 0.16});
        }
        // A diffuse positive background lobe, off-centre, so the field is not symmetric.
        l.push_back({{0.10, -0.05, 0.08}, 0.35, 0.45});
        return l;
    }();
    return lobes;
}

double orbitalPsi(glm::dvec3 q) {
    double psi = 0.0;
    for (const Lobe& l : orbitalLobes()) {
        const glm::dvec3 d = q - l.centre;
        psi += l.amplitude * std::exp(-glm::dot(d, d) / (2.0 * l.width * l.width));
    }
    return psi;
}

// --- phantom ----------------------------------------------------------------------------------
// The 3D Shepp–Logan head phantom: the ten-ellipsoid table of Kak & Slaney (1988, §3.2, the 3D
// extension), with the "modified" intensities of Toft (1996) so the values are a CT-like [0, 1]
// (skull 1, brain 0.2, ventricles 0, lesions 0.3). Every entry has θ = 0, so its Euler
// rotation reduces to a rotation about z by φ (degrees).
struct Ellipsoid {
    double value;        ///< added inside
    glm::dvec3 semiAxes; ///< a, b, c
    glm::dvec3 centre;   ///< x0, y0, z0
    double phiDeg;       ///< rotation about z
};

const std::vector<Ellipsoid>& phantomEllipsoids() {
    static const std::vector<Ellipsoid> e = {
        {1.0, {0.6900, 0.9200, 0.8100}, {0.00, 0.0000, 0.00}, 0},
        {-0.8, {0.6624, 0.8740, 0.7800}, {0.00, -0.0184, 0.00}, 0},
        {-0.2, {0.1100, 0.3100, 0.2200}, {0.22, 0.0000, 0.00}, -18},
        {-0.2, {0.1600, 0.4100, 0.2800}, {-0.22, 0.0000, 0.00}, 18},
        {0.1, {0.2100, 0.2500, 0.4100}, {0.00, 0.3500, -0.15}, 0},
        {0.1, {0.0460, 0.0460, 0.0500}, {0.00, 0.1000, 0.25}, 0},
        {0.1, {0.0460, 0.0460, 0.0500}, {0.00, -0.1000, 0.25}, 0},
        {0.1, {0.0460, 0.0230, 0.0500}, {-0.08, -0.6050, 0.00}, 0},
        {0.1, {0.0230, 0.0230, 0.0200}, {0.00, -0.6060, 0.00}, 0},
        {0.1, {0.0230, 0.0460, 0.0200}, {0.06, -0.6050, 0.00}, 0},
    };
    return e;
}

double phantomValue(glm::dvec3 q) {
    double v = 0.0;
    for (const Ellipsoid& e : phantomEllipsoids()) {
        const glm::dvec3 d = q - e.centre;
        const double c = std::cos(e.phiDeg * std::numbers::pi / 180.0);
        const double s = std::sin(e.phiDeg * std::numbers::pi / 180.0);
        // Into the ellipsoid's frame: rotate by −φ about z.
        const glm::dvec3 r(c * d.x + s * d.y, -s * d.x + c * d.y, d.z);
        const glm::dvec3 n = r / e.semiAxes;
        if (glm::dot(n, n) <= 1.0)
            v += e.value;
    }
    return std::clamp(v, 0.0, 1.0);
}

/// Marschner & Lobb (1994), eq. 1, at a point of [−1, 1]³.
double marschnerLobb(glm::dvec3 q, double fm, double alpha) {
    const double pi = std::numbers::pi;
    const double r = std::sqrt(q.x * q.x + q.y * q.y);
    const double rho = std::cos(2.0 * pi * fm * std::cos(pi * r / 2.0));
    return (1.0 - std::sin(pi * q.z / 2.0) + alpha * (1.0 + rho)) / (2.0 * (1.0 + alpha));
}

glm::ivec3 checkedDims(const std::string& name, std::optional<glm::ivec3> dims, glm::ivec3 fallback,
                       const std::string& prefix, const ResourceLimits& limits) {
    const glm::ivec3 d = dims.value_or(fallback);
    for (int a = 0; a < 3; ++a)
        if (d[a] < 2)
            throw InputError("", prefix + ".dims[" + std::to_string(a) + "]", std::to_string(d[a]),
                             "every dimension must be >= 2 (a grid needs at least one cell)");
    // Multiply step by step so the check itself cannot overflow.
    int64_t n = 1;
    for (int a = 0; a < 3; ++a) {
        if (n > limits.maxVoxels / d[a])
            throw InputError("", prefix + ".dims", dimsText(d),
                             "generator '" + name + "' would make more than " +
                                 std::to_string(limits.maxVoxels) +
                                 " samples, the limit (raise it with --max-voxels N; see "
                                 "docs/inputs.md)");
        n *= d[a];
    }
    return d;
}

// --- blobs ------------------------------------------------------------------------------------

/// min(1, Σ exp(−|p − c|²/0.02)) over three centres, p ∈ [0, 1]³ (docs/generators.md).
double blobsValue(glm::dvec3 p) {
    static constexpr glm::dvec3 kCentres[3] = {
        {0.35, 0.4, 0.5}, {0.65, 0.55, 0.45}, {0.5, 0.7, 0.6}};
    double s = 0;
    for (const glm::dvec3& c : kCentres)
        s += std::exp(-glm::dot(p - c, p - c) / 0.02);
    return std::min(1.0, s);
}

} // namespace

const std::vector<GeneratorInfo>& generatorList() {
    static const std::vector<GeneratorInfo> list = {
        {"corners3",
         "the paper's 3x3x3 example: 0 at vertices (0,0,0) and (2,2,2), 1 elsewhere",
         {3, 3, 3},
         "none (dims fixed at 3x3x3)"},
        {"constant", "the same value at every vertex", {8, 8, 8}, "value (0)"},
        {"ramp",
         "v0 + slope*(p_axis - origin_axis); trilinear interpolation is exact",
         {16, 16, 16},
         "axis (\"x\"|\"y\"|\"z\", \"x\"), v0 (0), slope (1)"},
        {"sphere",
         "distance from the box centre (iso-surfaces are spheres)",
         {32, 32, 32},
         "radius (informative: the iso-value a TF may step at)"},
        {"marschner-lobb",
         "Marschner-Lobb reconstruction test signal on the box mapped to [-1,1]^3",
         {41, 41, 41},
         "fm (6), alpha (0.25)"},
        {"orbital",
         "smooth stand-in for the HiPIP orbital: |psi|^2 of signed Gaussian lobes, 0..255",
         {64, 64, 64},
         "none"},
        {"phantom",
         "3D Shepp-Logan head phantom (10 ellipsoids), CT-like values in [0,1]",
         {128, 128, 128},
         "none"},
        {"blobs",
         "three Gaussian blobs in empty space, in [0,1]: the benchmarks' smooth field",
         {64, 64, 64},
         "none"},
    };
    return list;
}

Grid generateVolume(const std::string& name, std::optional<glm::ivec3> dims,
                    const nlohmann::json& params, std::optional<glm::dvec3> spacing,
                    std::optional<glm::dvec3> origin, const std::string& fieldPrefix,
                    const ResourceLimits& limits) {
    // Which generator, and its default size.
    const auto& list = generatorList();
    const auto info = std::find_if(list.begin(), list.end(),
                                   [&](const GeneratorInfo& g) { return g.name == name; });
    if (info == list.end()) {
        std::string known;
        for (const auto& g : list)
            known += (known.empty() ? "" : ", ") + g.name;
        throw InputError("", fieldPrefix + ".generator", name,
                         "unknown generator (known: " + known + ")");
    }

    // Geometry: spacing > 0 and a finite origin, then the dims.
    Box box;
    box.spacing = spacing.value_or(glm::dvec3(1.0));
    box.origin = origin.value_or(glm::dvec3(0.0));
    for (int a = 0; a < 3; ++a) {
        if (!(box.spacing[a] > 0) || !std::isfinite(box.spacing[a]))
            throw InputError("", fieldPrefix + ".spacing[" + std::to_string(a) + "]",
                             num(box.spacing[a]), "spacing must be a finite number > 0");
        if (!std::isfinite(box.origin[a]))
            throw InputError("", fieldPrefix + ".origin[" + std::to_string(a) + "]",
                             num(box.origin[a]), "origin must be finite");
    }
    if (name == "corners3" && dims)
        throw InputError("", fieldPrefix + ".dims", dimsText(*dims),
                         "corners3 is the paper's fixed 3x3x3 volume and takes no dims");
    box.dims = checkedDims(name, dims, info->defaultDims, fieldPrefix, limits);

    // The field itself, evaluated at every vertex in double and stored as float32.
    VertexFunction f;
    if (name == "corners3") {
        ParamReader p(params, fieldPrefix, name, {});
        f = [](int i, int j, int k) {
            const bool low = i == 0 && j == 0 && k == 0;
            const bool high = i == 2 && j == 2 && k == 2;
            return (low || high) ? 0.0 : 1.0;
        };
    } else if (name == "constant") {
        ParamReader p(params, fieldPrefix, name, {"value"});
        const double value = p.number("value", 0.0);
        f = [value](int, int, int) { return value; };
    } else if (name == "ramp") {
        ParamReader p(params, fieldPrefix, name, {"axis", "v0", "slope"});
        const std::string axisName = p.text("axis", "x");
        if (axisName != "x" && axisName != "y" && axisName != "z")
            throw InputError("", p.field("axis"), axisName, "axis must be \"x\", \"y\" or \"z\"");
        const int axis = axisName[0] - 'x';
        const double v0 = p.number("v0", 0.0), slope = p.number("slope", 1.0);
        f = [=](int i, int j, int k) {
            const int n = axis == 0 ? i : axis == 1 ? j : k;
            return v0 + slope * (n * box.spacing[axis]);
        };
    } else if (name == "sphere") {
        ParamReader p(params, fieldPrefix, name, {"radius"});
        const double radius = p.number("radius", 1.0); // informative only: see docs/generators.md
        if (!(radius > 0))
            throw InputError("", p.field("radius"), num(radius), "radius must be > 0");
        const glm::dvec3 centre = box.origin + 0.5 * glm::dvec3(box.dims - 1) * box.spacing;
        f = [=](int i, int j, int k) { return glm::length(box.world(i, j, k) - centre); };
    } else if (name == "marschner-lobb") {
        ParamReader p(params, fieldPrefix, name, {"fm", "alpha"});
        const double fm = p.number("fm", 6.0), alpha = p.number("alpha", 0.25);
        if (!(alpha >= 0))
            throw InputError("", p.field("alpha"), num(alpha), "alpha must be >= 0");
        f = [=](int i, int j, int k) { return marschnerLobb(box.unit(i, j, k), fm, alpha); };
    } else if (name == "orbital") {
        ParamReader p(params, fieldPrefix, name, {});
        double peak = 0.0;
        for (int k = 0; k < box.dims.z; ++k)
            for (int j = 0; j < box.dims.y; ++j)
                for (int i = 0; i < box.dims.x; ++i) {
                    const double psi = orbitalPsi(box.unit(i, j, k));
                    peak = std::max(peak, psi * psi);
                }
        const double scale = peak > 0 ? 255.0 / peak : 0.0;
        f = [=](int i, int j, int k) {
            const double psi = orbitalPsi(box.unit(i, j, k));
            return std::min(255.0, psi * psi * scale);
        };
    } else if (name == "blobs") {
        ParamReader p(params, fieldPrefix, name, {});
        f = [=](int i, int j, int k) { return blobsValue(0.5 * (box.unit(i, j, k) + 1.0)); };
    } else { // phantom
        ParamReader p(params, fieldPrefix, name, {});
        f = [=](int i, int j, int k) { return phantomValue(box.unit(i, j, k)); };
    }

    std::vector<float> values = sampleAll(box, f);
    GridProvenance prov;
    prov.source = "generator:" + name;
    prov.sha256 = sha256Hex(values.data(), values.size() * sizeof(float));
    prov.dtype = "float32";
    return Grid(box.dims, box.spacing, box.origin, std::move(values), std::move(prov));
}

} // namespace dvrx
