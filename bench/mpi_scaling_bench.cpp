// MPI strong and weak scaling (issue 19, item 4; not a test): `mpirun -np N dvrx render` at
// N = 1, 2, 3, 4, 6, 8 ranks on one scene (strong) and on a volume grown with N (weak), each
// rank's region rendered alone in this process (its CPU time: the quantity the cost model is
// checked against on a machine with fewer cores than ranks), a fitted cost model and its
// prediction at 16, 64 and 256 nodes (docs/distributed.md, "Scaling").
//
//   build/bench/dvrx_mpi_scaling_bench --dvrx build/dvrx [-o DIR] [--runs R] [--ranks 1,2,...]
//       [--algos a,b] [--strong-n N] [--weak-n1 N] [--image S] [--predict 16,64,256]
//       [--replot DIR/mpi-scaling.json]
//
// Writes DIR/mpi-scaling.csv, .json, .md (the tables, the fit) and DIR/<mode>-<algo>.svg.
// `make bench-mpi` runs it into bench/results/mpi-scaling.
//
// The scene: scenes/marschner-lobb-dense.json on n³ vertices, σ scaled by 127/(n − 1) so that
// every n has the optical depth of the 128³ scene (as bench/scaling_bench.cpp does), written
// into DIR/scenes/ and loaded from there by both the mpirun runs and this process.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <spawn.h>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <sys/wait.h>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench/bench_support.h"
#include "core/allocator.h"
#include "core/error.h"
#include "io/scene.h"
#include "mpi/decomposition.h"
#include "renderers/renderers.h"
#include "report/svg_plot.h"

extern char** environ;

using namespace dvrx;
using nlohmann::json;
using report::PlotSeries;
using report::PlotSpec;
namespace fs = std::filesystem;

namespace {

std::vector<int> intList(const std::string& s) {
    std::vector<int> out;
    std::stringstream ss(s);
    for (std::string item; std::getline(ss, item, ',');)
        out.push_back(std::stoi(item));
    return out;
}

std::vector<std::string> nameList(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    for (std::string item; std::getline(ss, item, ',');)
        out.push_back(item);
    return out;
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

/// Vertices per axis of the weak-scaling volume at `ranks`: (n − 1)³ cells ∝ ranks.
int weakN(int n1, int ranks) {
    return int(std::lround(double(n1 - 1) * std::cbrt(double(ranks)))) + 1;
}

/// scenes/marschner-lobb-dense.json on n³ vertices (σ scaled to the 128³ optical depth) with an
/// S² image, written into `dir`.
fs::path sceneFile(const fs::path& dir, int n, int image) {
    const fs::path path = dir / ("marschner-lobb-dense-" + std::to_string(n) + ".json");
    if (fs::exists(path))
        return path;
    std::ifstream in(fs::path(DVRX_SOURCE_DIR) / "scenes" / "marschner-lobb-dense.json");
    json s = json::parse(in);
    s["name"] = "marschner-lobb-dense-" + std::to_string(n);
    s["volume"]["dims"] = {n, n, n};
    for (auto& p : s["transfer_function"]["points"])
        p[4] = p[4].get<double>() * 127.0 / double(n - 1);
    s["image"] = {{"width", image}, {"height", image}};
    fs::create_directories(dir);
    bench::writeTextFile(path, s.dump(2));
    return path;
}

/// One `mpirun -np N dvrx render --json` (N = 0: dvrx alone): its wall time, the CPU time and
/// the largest resident set of the whole process tree (wait4 on mpirun: the ranks are its
/// children), and dvrx's JSON.
struct Launch {
    double wall = 0, user = 0, sys = 0, maxRssMiB = 0;
    json out;
};

Launch launch(const std::vector<std::string>& args, const fs::path& stdoutFile) {
    std::vector<std::string> a = args;
    std::vector<char*> argv;
    for (auto& s : a)
        argv.push_back(s.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, stdoutFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    pid_t pid = -1;
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0)
        throw std::runtime_error("cannot start " + args[0] + " (Open MPI's mpirun: openmpi-bin)");
    int status = 0;
    struct rusage ru {};
    wait4(pid, &status, 0, &ru);
    Launch l;
    l.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
        throw std::runtime_error(args[0] + " failed (see stderr above)");
    l.user = double(ru.ru_utime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec);
    l.sys = double(ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_stime.tv_usec);
    l.maxRssMiB = double(ru.ru_maxrss) / 1024.0; // KiB; the largest process of the tree
    std::ifstream in(stdoutFile);
    l.out = json::parse(in);
    return l;
}

/// One measured point under mpirun: medians of the runs.
struct MpiPoint {
    std::string mode, algo;
    int ranks = 0, n = 0, image = 0;
    double wall = 0, seconds = 0, regionRender = 0, composite = 0, wait = 0, user = 0, sys = 0;
    double maxRssMiB = 0; ///< the largest process under mpirun (wait4's ru_maxrss)
    double rankRssMiB =
        0; ///< the largest rank's peak RSS when dvrx's JSON reports it (NaN otherwise)
};

/// One region rendered alone in this process (1 thread): what rank r of N computes.
struct RegionPoint {
    std::string mode, algo;
    int ranks = 0, n = 0, region = 0;
    int64_t cells = 0, occupied = 0, totalCells = 0;
    double cpu = 0; ///< CPU seconds of the region render, median
};

double cpuNow() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

/// Per cell of `grid`: 1 when the TF is not transparent over the cell's value range.
std::vector<uint8_t> occupancy(const Grid& grid, const TransferFunction& tf) {
    const glm::ivec3 c = grid.cellDims();
    std::vector<uint8_t> occ(size_t(c.x) * size_t(c.y) * size_t(c.z), 0);
    for (int k = 0; k < c.z; ++k)
        for (int j = 0; j < c.y; ++j)
            for (int i = 0; i < c.x; ++i) {
                float lo = grid.value(i, j, k), hi = lo;
                for (int d = 1; d < 8; ++d) {
                    const float v = grid.value(i + (d & 1), j + ((d >> 1) & 1), k + (d >> 2));
                    lo = std::min(lo, v);
                    hi = std::max(hi, v);
                }
                occ[(size_t(k) * size_t(c.y) + size_t(j)) * size_t(c.x) + size_t(i)] =
                    tf.transparentOver(lo, hi) ? 0 : 1;
            }
    return occ;
}

int64_t occupiedIn(const std::vector<uint8_t>& occ, glm::ivec3 c, const CellWindow& w) {
    int64_t sum = 0;
    const glm::ivec3 hi = glm::min(w.hi, c);
    for (int k = w.lo.z; k < hi.z; ++k)
        for (int j = w.lo.y; j < hi.y; ++j)
            for (int i = w.lo.x; i < hi.x; ++i)
                sum += occ[(size_t(k) * size_t(c.y) + size_t(j)) * size_t(c.x) + size_t(i)];
    return sum;
}

/// The cost model (docs/distributed.md, "Scaling"), per algorithm: a rank's render takes
/// a·(occupied cells of its region) + b·(ray–cell crossings in its occupied cells) + c, where
/// c is what every rank pays whatever its region (every ray of the image is traced on every
/// rank, its chord walked through the other regions as gaps; the image buffers); compositing
/// takes s·⌈log₂ N⌉ (MPI_Reduce over a binary tree, each step a whole image).
struct Model {
    double a = 0, b = 0, c = 0, s = 0;
    double r2 = 0;
    int points = 0;
    double render(double occupied, double crossings) const {
        return a * occupied + b * crossings + c;
    }
};

/// Ray–cell crossings in `occupied` cells of an n³ volume that fills an S² image: each cell is
/// crossed by about S²/(n − 1)² rays.
double crossings(double occupied, int image, int n) {
    return occupied * double(image) * double(image) / (double(n - 1) * double(n - 1));
}

int log2Steps(int n) {
    int k = 0;
    while ((1 << k) < n)
        ++k;
    return k;
}

/// Least squares of y on the columns `cols` of x (at most 3), by the normal equations; the
/// coefficients of the other columns 0.
std::array<double, 3> leastSquares(const std::vector<std::array<double, 3>>& x,
                                   const std::vector<double>& y, const std::vector<int>& cols) {
    const size_t k = cols.size();
    double m[3][4] = {};
    for (size_t p = 0; p < x.size(); ++p)
        for (size_t i = 0; i < k; ++i) {
            for (size_t j = 0; j < k; ++j)
                m[i][j] += x[p][size_t(cols[i])] * x[p][size_t(cols[j])];
            m[i][3] += x[p][size_t(cols[i])] * y[p];
        }
    for (size_t i = 0; i < k; ++i) {
        size_t pivot = i;
        for (size_t r = i + 1; r < k; ++r)
            if (std::abs(m[r][i]) > std::abs(m[pivot][i]))
                pivot = r;
        std::swap(m[i], m[pivot]);
        if (std::abs(m[i][i]) < 1e-300)
            return {0, 0, 0};
        for (size_t r = 0; r < k; ++r)
            if (r != i) {
                const double f = m[r][i] / m[i][i];
                for (size_t c = i; c < 4; ++c)
                    m[r][c] -= f * m[i][c];
            }
    }
    std::array<double, 3> out{0, 0, 0};
    for (size_t i = 0; i < k; ++i)
        out[size_t(cols[i])] = m[i][3] / m[i][i];
    return out;
}

Model fitModel(const std::string& algo, const std::vector<RegionPoint>& regions,
               const std::vector<MpiPoint>& mpi, int image) {
    // Columns scaled to ~1 so that the normal equations are well conditioned.
    constexpr double kCellScale = 1e-6, kCrossScale = 1e-7;
    std::vector<std::array<double, 3>> x;
    std::vector<double> y;
    for (const auto& r : regions)
        if (r.algo == algo) {
            x.push_back({double(r.occupied) * kCellScale,
                         crossings(double(r.occupied), image, r.n) * kCrossScale, 1.0});
            y.push_back(r.cpu);
        }
    Model m;
    m.points = int(y.size());
    // Non-negative least squares by enumeration: of every set of columns, the one with the
    // least residual whose coefficients are all ≥ 0.
    double best = std::numeric_limits<double>::infinity();
    std::array<double, 3> coef{0, 0, 0};
    for (int mask = 1; mask < 8; ++mask) {
        std::vector<int> cols;
        for (int k = 0; k < 3; ++k)
            if (mask & (1 << k))
                cols.push_back(k);
        if (y.size() < cols.size())
            continue;
        const std::array<double, 3> c = leastSquares(x, y, cols);
        if (std::any_of(c.begin(), c.end(), [](double v) { return v < 0; }))
            continue;
        double res = 0;
        for (size_t p = 0; p < y.size(); ++p) {
            const double f = c[0] * x[p][0] + c[1] * x[p][1] + c[2] * x[p][2];
            res += (y[p] - f) * (y[p] - f);
        }
        if (res < best) {
            best = res;
            coef = c;
        }
    }
    m.a = coef[0] * kCellScale;
    m.b = coef[1] * kCrossScale;
    m.c = coef[2];
    double mean = 0, ssTot = 0;
    for (double v : y)
        mean += v / double(y.size());
    for (double v : y)
        ssTot += (v - mean) * (v - mean);
    m.r2 = ssTot > 0 && std::isfinite(best) ? 1 - best / ssTot : 1;
    // s through the origin on the measured compositing times (N ≥ 2).
    double num = 0, den = 0;
    for (const auto& p : mpi)
        if (p.algo == algo && p.ranks > 1) {
            num += p.composite * log2Steps(p.ranks);
            den += double(log2Steps(p.ranks)) * log2Steps(p.ranks);
        }
    m.s = den > 0 ? num / den : 0;
    return m;
}

/// The model's time at N nodes for one decomposition of `grid`'s occupancy.
struct Prediction {
    std::string mode, algo;
    int ranks = 0, n = 0;
    double render = 0, composite = 0, total = 0;
    double compositeNet = 0, totalNet = 0; ///< compositing over a link instead (netStepSeconds)
    int64_t maxOccupied = 0;
};

/// The link the network form of the model assumes: 100 Gb/s (InfiniBand EDR class).
constexpr double kLinkBytesPerSecond = 12.5e9;

/// One step of the reduce over a network: the over operator on a whole S² image (mpi::overInto,
/// timed here, median of 15) plus the image's float32 RGBA over the link.
double netStepSeconds(int image) {
    const size_t pixels = size_t(image) * size_t(image);
    std::vector<float> front(4 * pixels, 0.25f), back(4 * pixels, 0.5f);
    const double op = bench::timeIt(15, [&] { mpi::overInto(front.data(), back.data(), pixels); });
    return op + double(16 * pixels) / kLinkBytesPerSecond;
}

/// The scene of a mode at N ranks (vertices per axis).
int modeN(const std::string& mode, int ranks, int strongN, int weakN1) {
    return mode == "strong" ? strongN : weakN(weakN1, ranks);
}

struct Settings {
    fs::path out = "mpi-scaling-out", dvrx = "build/dvrx", replot;
    int runs = 3, strongN = 128, weakN1 = 64, image = 256;
    std::vector<int> ranks = {1, 2, 3, 4, 6, 8}, predict = {16, 64, 256};
    std::vector<std::string> algos = {"ray-face-data", "proj-face-data", "ray-regular"};
};

/// The largest per-rank peak RSS in MiB that `dvrx render --json` reports under mpirun (its
/// "ranks" array: peak_rss_bytes per rank, docs/distributed.md); NaN when it reports none.
double jsonRankRssMiB(const json& j) {
    double worst = std::nan("");
    if (!j.contains("ranks") || !j["ranks"].is_array())
        return worst;
    for (const json& r : j["ranks"])
        if (r.contains("peak_rss_bytes") && r["peak_rss_bytes"].is_number()) {
            const double mib = r["peak_rss_bytes"].get<double>() / (1024.0 * 1024.0);
            worst = std::isfinite(worst) ? std::max(worst, mib) : mib;
        }
    return worst;
}

MpiPoint measureMpi(const Settings& st, const std::string& mode, const std::string& algo, int ranks,
                    const fs::path& scene, int n) {
    const fs::path tmp = st.out / "tmp";
    fs::create_directories(tmp);
    std::vector<std::string> args = {"mpirun",
                                     "--allow-run-as-root",
                                     "--oversubscribe",
                                     "--bind-to",
                                     "none",
                                     "-q",
                                     "-np",
                                     std::to_string(ranks),
                                     st.dvrx.string(),
                                     "render",
                                     scene.string(),
                                     "--algo",
                                     algo,
                                     "--metrics",
                                     "none",
                                     "--threads",
                                     "1",
                                     "--no-png",
                                     "--json",
                                     "-o",
                                     (tmp / "out.exr").string()};
    std::vector<double> wall, seconds, region, composite, wait, user, sys, rss, rankRss;
    for (int r = 0; r < st.runs; ++r) {
        const Launch l = launch(args, tmp / "stdout.json");
        const json& s = l.out["stats"];
        wall.push_back(l.wall);
        seconds.push_back(l.out["seconds"].get<double>());
        region.push_back(s.value("region_render_seconds", l.out["seconds"].get<double>()));
        composite.push_back(s.value("composite_seconds", 0.0));
        wait.push_back(s.value("wait_seconds", 0.0));
        user.push_back(l.user);
        sys.push_back(l.sys);
        rss.push_back(l.maxRssMiB);
        if (const double v = jsonRankRssMiB(l.out); std::isfinite(v))
            rankRss.push_back(v);
    }
    fs::remove_all(tmp);
    MpiPoint p;
    p.mode = mode;
    p.algo = algo;
    p.ranks = ranks;
    p.n = n;
    p.image = st.image;
    p.wall = bench::median(wall);
    p.seconds = bench::median(seconds);
    p.regionRender = bench::median(region);
    p.composite = bench::median(composite);
    p.wait = bench::median(wait);
    p.user = bench::median(user);
    p.sys = bench::median(sys);
    p.maxRssMiB = bench::median(rss);
    p.rankRssMiB = rankRss.empty() ? std::nan("") : bench::median(rankRss);
    return p;
}

/// Every region of decompose(cells, ranks) rendered alone, 1 thread, median CPU of the runs.
std::vector<RegionPoint> measureRegions(const Settings& st, const std::string& mode,
                                        const AlgorithmInfo& algo, int ranks, const Scene& scene,
                                        const std::vector<uint8_t>& occ) {
    const glm::ivec3 c = scene.grid.cellDims();
    const mpi::Decomposition d = mpi::decompose(c, ranks);
    const Camera camera = scene.makeCamera();
    RenderOptions o = scene.render;
    o.threads = 1;
    o.metrics = MetricSet::none();
    std::vector<RegionPoint> out;
    for (int r = 0; r < ranks; ++r) {
        const Volume region{scene.grid, scene.tf, ranks == 1 ? CellWindow{} : d.regions[size_t(r)]};
        std::vector<double> cpu;
        for (int k = 0; k < st.runs; ++k) {
            const double t0 = cpuNow();
            (void)algo.render(region, camera, o);
            cpu.push_back(cpuNow() - t0);
        }
        RegionPoint p;
        p.mode = mode;
        p.algo = algo.name;
        p.ranks = ranks;
        p.n = scene.grid.dims().x;
        p.region = r;
        p.cells = mpi::windowCells(d.regions[size_t(r)]);
        p.occupied = occupiedIn(occ, c, d.regions[size_t(r)]);
        p.totalCells = int64_t(c.x) * c.y * c.z;
        p.cpu = bench::median(cpu);
        out.push_back(p);
    }
    return out;
}

json toJson(const MpiPoint& p) {
    return {{"mode", p.mode},
            {"algorithm", p.algo},
            {"ranks", p.ranks},
            {"n", p.n},
            {"image", p.image},
            {"wall", p.wall},
            {"seconds", p.seconds},
            {"region_render_seconds", p.regionRender},
            {"composite_seconds", p.composite},
            {"wait_seconds", p.wait},
            {"user", p.user},
            {"sys", p.sys},
            {"max_rss_mib", p.maxRssMiB},
            {"rank_rss_mib", std::isfinite(p.rankRssMiB) ? json(p.rankRssMiB) : json(nullptr)}};
}

MpiPoint mpiFromJson(const json& j) {
    MpiPoint p;
    p.mode = j["mode"];
    p.algo = j["algorithm"];
    p.ranks = j["ranks"];
    p.n = j["n"];
    p.image = j["image"];
    p.wall = j["wall"];
    p.seconds = j["seconds"];
    p.regionRender = j["region_render_seconds"];
    p.composite = j["composite_seconds"];
    p.wait = j["wait_seconds"];
    p.user = j["user"];
    p.sys = j["sys"];
    p.maxRssMiB = j["max_rss_mib"];
    p.rankRssMiB = j["rank_rss_mib"].is_null() ? std::nan("") : j["rank_rss_mib"].get<double>();
    return p;
}

json toJson(const RegionPoint& p) {
    return {{"mode", p.mode},
            {"algorithm", p.algo},
            {"ranks", p.ranks},
            {"n", p.n},
            {"region", p.region},
            {"cells", p.cells},
            {"occupied", p.occupied},
            {"total_cells", p.totalCells},
            {"cpu", p.cpu}};
}

RegionPoint regionFromJson(const json& j) {
    RegionPoint p;
    p.mode = j["mode"];
    p.algo = j["algorithm"];
    p.ranks = j["ranks"];
    p.n = j["n"];
    p.region = j["region"];
    p.cells = j["cells"];
    p.occupied = j["occupied"];
    p.totalCells = j["total_cells"];
    p.cpu = j["cpu"];
    return p;
}

/// The slowest region's CPU seconds at (mode, algo, ranks).
double maxRegionCpu(const std::vector<RegionPoint>& regions, const std::string& mode,
                    const std::string& algo, int ranks) {
    double m = 0;
    for (const auto& r : regions)
        if (r.mode == mode && r.algo == algo && r.ranks == ranks)
            m = std::max(m, r.cpu);
    return m;
}

std::string scalingPlot(const std::string& mode, const std::string& algo,
                        const std::vector<MpiPoint>& mpi, const std::vector<RegionPoint>& regions,
                        const std::vector<Prediction>& pred, const Settings& st) {
    PlotSpec spec;
    spec.title = mode + " scaling, " + algo + ", " +
                 (mode == "strong" ? std::to_string(st.strongN) + "³"
                                   : std::to_string(st.weakN1 - 1) + "³·N cells") +
                 ", " + std::to_string(st.image) + "²";
    spec.xLabel = "ranks N (1–8 measured on 2 cores: oversubscribed above 2; model: N nodes)";
    spec.width = 1040;
    spec.yLabel = "seconds";
    spec.logX = spec.logY = true;
    auto series = [&](const std::string& name, bool dashed, auto value) {
        PlotSeries s;
        s.name = name;
        s.connect = true;
        s.dashed = dashed;
        for (const auto& p : mpi)
            if (p.mode == mode && p.algo == algo) {
                const double v = value(p);
                s.points.push_back({double(p.ranks), v,
                                    std::to_string(p.ranks) + " ranks, " + std::to_string(p.n) +
                                        "³: " + fmt("%.3f s", v)});
            }
        spec.series.push_back(std::move(s));
    };
    series("wall of mpirun", false, [](const MpiPoint& p) { return p.wall; });
    series("rank 0's render (wall)", false, [](const MpiPoint& p) { return p.seconds; });
    series("CPU of all ranks / N", false,
           [](const MpiPoint& p) { return (p.user + p.sys) / p.ranks; });
    series("slowest region alone (CPU) + compositing", false, [&](const MpiPoint& p) {
        return maxRegionCpu(regions, mode, algo, p.ranks) + p.composite;
    });
    for (const bool net : {false, true}) {
        PlotSeries model;
        model.name = net ? "model (100 Gb/s link)" : "model (compositing as measured)";
        model.connect = true;
        model.dashed = true;
        model.color = net ? "#999999" : "#444444";
        for (const auto& p : pred)
            if (p.mode == mode && p.algo == algo) {
                const double t = net ? p.totalNet : p.total;
                model.points.push_back(
                    {double(p.ranks), t, std::to_string(p.ranks) + " nodes: " + fmt("%.3f s", t)});
            }
        spec.series.push_back(std::move(model));
    }
    return report::renderSvgPlot(spec);
}

} // namespace

namespace {

int runBench(int argc, char** argv) {
    Settings st;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        const bool more = i + 1 < argc;
        if (a == "-o" && more)
            st.out = argv[++i];
        else if (a == "--dvrx" && more)
            st.dvrx = fs::absolute(argv[++i]);
        else if (a == "--runs" && more)
            st.runs = std::max(1, std::atoi(argv[++i]));
        else if (a == "--ranks" && more)
            st.ranks = intList(argv[++i]);
        else if (a == "--predict" && more)
            st.predict = intList(argv[++i]);
        else if (a == "--algos" && more)
            st.algos = nameList(argv[++i]);
        else if (a == "--strong-n" && more)
            st.strongN = std::atoi(argv[++i]);
        else if (a == "--weak-n1" && more)
            st.weakN1 = std::atoi(argv[++i]);
        else if (a == "--image" && more)
            st.image = std::atoi(argv[++i]);
        else if (a == "--replot" && more)
            st.replot = argv[++i];
        else {
            std::fprintf(stderr, "dvrx_mpi_scaling_bench: unknown or incomplete option %s\n",
                         argv[i]);
            return 2;
        }
    }
    fs::create_directories(st.out);
    const fs::path scenes = st.out / "scenes";
    std::vector<MpiPoint> mpi;
    std::vector<RegionPoint> regions;
    const std::vector<std::string> modes = {"strong", "weak"};
    if (!st.replot.empty()) {
        std::ifstream in(st.replot);
        const json j = json::parse(in);
        for (const auto& p : j["mpirun"])
            mpi.push_back(mpiFromJson(p));
        for (const auto& p : j["regions"])
            regions.push_back(regionFromJson(p));
        const json& s = j["settings"];
        st.runs = s["runs"];
        st.strongN = s["strong_n"];
        st.weakN1 = s["weak_n1"];
        st.image = s["image"];
        st.ranks = s["ranks"].get<std::vector<int>>();
        st.algos = s["algorithms"].get<std::vector<std::string>>();
    } else {
        const auto& registry = builtAlgorithms();
        for (const std::string& mode : modes)
            for (int ranks : st.ranks) {
                const int n = modeN(mode, ranks, st.strongN, st.weakN1);
                const fs::path scene = sceneFile(scenes, n, st.image);
                const Scene loaded = loadScene(scene);
                const std::vector<uint8_t> occ = occupancy(loaded.grid, loaded.tf);
                for (const std::string& algo : st.algos) {
                    const MpiPoint p = measureMpi(st, mode, algo, ranks, scene, n);
                    std::printf("%-6s %-15s N=%d %3d³  wall %7.3f  rank0 %7.3f  region %7.3f  "
                                "composite %6.4f  user %7.3f  maxrss %6.1f MiB\n",
                                mode.c_str(), algo.c_str(), ranks, n, p.wall, p.seconds,
                                p.regionRender, p.composite, p.user, p.maxRssMiB);
                    std::fflush(stdout);
                    mpi.push_back(p);
                    const auto r = measureRegions(st, mode, registry.require(algo, "--algos"),
                                                  ranks, loaded, occ);
                    regions.insert(regions.end(), r.begin(), r.end());
                }
            }
    }

    // The fit, and the model at the measured N and at the predicted node counts.
    std::map<std::string, Model> models;
    for (const std::string& algo : st.algos)
        models[algo] = fitModel(algo, regions, mpi, st.image);
    std::vector<int> allN = st.ranks;
    allN.insert(allN.end(), st.predict.begin(), st.predict.end());
    std::vector<Prediction> pred;
    const double netStep = netStepSeconds(st.image);
    for (const std::string& mode : modes)
        for (int ranks : allN) {
            const int n = modeN(mode, ranks, st.strongN, st.weakN1);
            const Scene scene = loadScene(sceneFile(scenes, n, st.image));
            const std::vector<uint8_t> occ = occupancy(scene.grid, scene.tf);
            const glm::ivec3 c = scene.grid.cellDims();
            const mpi::Decomposition d = mpi::decompose(c, ranks);
            int64_t maxOcc = 0;
            for (const CellWindow& w : d.regions)
                maxOcc = std::max(maxOcc, occupiedIn(occ, c, w));
            for (const std::string& algo : st.algos) {
                const Model& m = models[algo];
                Prediction p;
                p.mode = mode;
                p.algo = algo;
                p.ranks = ranks;
                p.n = n;
                p.maxOccupied = maxOcc;
                p.render = m.render(double(maxOcc), crossings(double(maxOcc), st.image, n));
                p.composite = m.s * log2Steps(ranks);
                p.total = p.render + p.composite;
                p.compositeNet = netStep * log2Steps(ranks);
                p.totalNet = p.render + p.compositeNet;
                pred.push_back(p);
            }
        }

    // Tables: CSV and JSON of every point, Markdown of the points, the fit and the prediction.
    std::ostringstream csv;
    csv << "mode,algorithm,ranks,n,image,wall,seconds,region_render_seconds,composite_seconds,"
           "wait_seconds,user,sys,cpu_per_rank,max_region_cpu,model_render_seconds,model_seconds,"
           "max_rss_mib,"
           "rank_rss_mib\n";
    std::ostringstream md;
    md << "Medians of " << st.runs
       << " runs, `--threads 1` a rank, `--metrics none`; every point above 2 ranks is "
          "oversubscribed on this 2-core machine. cpu/rank = (user + sys of all ranks) / N; "
          "max region = the slowest region rendered alone in one process (CPU seconds); model "
          "render = the fitted cost of the slowest region (compare with max region), model = it "
          "plus the fitted compositing.\n\n"
          "| mode | algorithm | N | volume | wall (mpirun) s | rank 0 render s | region render s "
          "| composite s | user+sys all ranks s | cpu/rank s | max region CPU s | model render s | "
          "model s | max RSS of a process MiB | peak RSS of a rank (--json) MiB |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    auto predictionAt = [&](const std::string& mode, const std::string& algo, int ranks) {
        for (const auto& p : pred)
            if (p.mode == mode && p.algo == algo && p.ranks == ranks)
                return p;
        return Prediction{};
    };
    for (const auto& p : mpi) {
        const double cpuRank = (p.user + p.sys) / p.ranks;
        const double maxRegion = maxRegionCpu(regions, p.mode, p.algo, p.ranks);
        const Prediction model = predictionAt(p.mode, p.algo, p.ranks);
        csv << p.mode << "," << p.algo << "," << p.ranks << "," << p.n << "," << p.image << ","
            << fmt("%.6g", p.wall) << "," << fmt("%.6g", p.seconds) << ","
            << fmt("%.6g", p.regionRender) << "," << fmt("%.6g", p.composite) << ","
            << fmt("%.6g", p.wait) << "," << fmt("%.6g", p.user) << "," << fmt("%.6g", p.sys) << ","
            << fmt("%.6g", cpuRank) << "," << fmt("%.6g", maxRegion) << ","
            << fmt("%.6g", model.render) << "," << fmt("%.6g", model.total) << ","
            << fmt("%.6g", p.maxRssMiB) << ","
            << (std::isfinite(p.rankRssMiB) ? fmt("%.6g", p.rankRssMiB) : "") << "\n";
        md << "| " << p.mode << " | " << p.algo << " | " << p.ranks << " | " << p.n << "³ | "
           << fmt("%.3f", p.wall) << " | " << fmt("%.3f", p.seconds) << " | "
           << fmt("%.3f", p.regionRender) << " | " << fmt("%.4f", p.composite) << " | "
           << fmt("%.3f", p.user + p.sys) << " | " << fmt("%.3f", cpuRank) << " | "
           << fmt("%.3f", maxRegion) << " | " << fmt("%.3f", model.render) << " | "
           << fmt("%.3f", model.total) << " | " << fmt("%.1f", p.maxRssMiB) << " | "
           << (std::isfinite(p.rankRssMiB) ? fmt("%.1f", p.rankRssMiB) : "—") << " |\n";
    }
    md << "\nFit per algorithm (region CPU seconds = a·occupied cells of the region + b·ray–cell "
          "crossings in them (occupied · S²/(n − 1)²) + c, what every rank pays (every ray traced, "
          "its chord walked); compositing = s·⌈log₂ N⌉):\n\n"
          "| algorithm | a (µs per occupied cell) | b (ns per ray–cell crossing) | "
          "c (s, every rank) | c per ray (µs, S² rays) | s (s per reduce step) | R² | region "
          "points |\n"
          "|---|---|---|---|---|---|---|---|\n";
    json fit = json::object();
    for (const std::string& algo : st.algos) {
        const Model& m = models[algo];
        md << "| " << algo << " | " << fmt("%.4f", m.a * 1e6) << " | " << fmt("%.4f", m.b * 1e9)
           << " | " << fmt("%.4f", m.c) << " | "
           << fmt("%.3f", m.c * 1e6 / (double(st.image) * st.image)) << " | " << fmt("%.4f", m.s)
           << " | " << fmt("%.3f", m.r2) << " | " << m.points << " |\n";
        fit[algo] = {{"a", m.a}, {"b", m.b},   {"c", m.c},
                     {"s", m.s}, {"r2", m.r2}, {"points", m.points}};
    }
    md << "\nModel at N nodes (one rank a node). composite: s as measured here (oversubscribed "
          "ranks on one machine); net: one reduce step = the over operator on the whole image, "
          "timed here, + its float32 RGBA over a 100 Gb/s link ("
       << fmt("%.5f", netStep)
       << " s a step):\n\n"
          "| mode | algorithm | N | volume | max occupied cells of a region | render s | "
          "composite s | total s | t(1)/t(N) | composite (net) s | total (net) s | t(1)/t(N) "
          "(net) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    json predJson = json::array();
    for (const auto& p : pred) {
        const double t1 = predictionAt(p.mode, p.algo, 1).total;
        md << "| " << p.mode << " | " << p.algo << " | " << p.ranks << " | " << p.n << "³ | "
           << p.maxOccupied << " | " << fmt("%.4f", p.render) << " | " << fmt("%.4f", p.composite)
           << " | " << fmt("%.4f", p.total) << " | " << fmt("%.2f", t1 / p.total) << " | "
           << fmt("%.4f", p.compositeNet) << " | " << fmt("%.4f", p.totalNet) << " | "
           << fmt("%.2f", t1 / p.totalNet) << " |\n";
        predJson.push_back({{"mode", p.mode},
                            {"algorithm", p.algo},
                            {"ranks", p.ranks},
                            {"n", p.n},
                            {"max_occupied", p.maxOccupied},
                            {"render", p.render},
                            {"composite", p.composite},
                            {"total", p.total},
                            {"composite_net", p.compositeNet},
                            {"total_net", p.totalNet}});
    }
    md << "\nt(1)/t(N): strong scaling, the speed-up (ideal N); weak scaling, the efficiency "
          "(ideal 1; above 1 because the image is fixed: a region of the larger volume covers "
          "fewer pixels, so its ray–cell crossings fall as N^(−2/3)).\n";
    json all = {{"settings",
                 {{"runs", st.runs},
                  {"strong_n", st.strongN},
                  {"weak_n1", st.weakN1},
                  {"image", st.image},
                  {"ranks", st.ranks},
                  {"algorithms", st.algos}}},
                {"mpirun", json::array()},
                {"regions", json::array()},
                {"fit", fit},
                {"net_step_seconds", netStep},
                {"prediction", predJson}};
    for (const auto& p : mpi)
        all["mpirun"].push_back(toJson(p));
    for (const auto& r : regions)
        all["regions"].push_back(toJson(r));
    bench::writeTextFile(st.out / "mpi-scaling.csv", csv.str());
    bench::writeTextFile(st.out / "mpi-scaling.md", md.str());
    bench::writeTextFile(st.out / "mpi-scaling.json", all.dump(1));
    for (const std::string& mode : modes)
        for (const std::string& algo : st.algos)
            bench::writeTextFile(st.out / (mode + "-" + algo + ".svg"),
                                 scalingPlot(mode, algo, mpi, regions, pred, st));
    std::printf("Wrote %s/mpi-scaling.csv, .json, .md and the plots\n", st.out.string().c_str());
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    configureAllocator();
    try {
        return runBench(argc, argv);
    } catch (const InputError& e) {
        std::fprintf(stderr, "dvrx_mpi_scaling_bench: %s\n", e.message().c_str());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "dvrx_mpi_scaling_bench: %s\n", e.what());
    }
    return 2;
}
