#include "mpi/distributed.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <map>
#include <utility>
#include <vector>

#include <sys/resource.h>

#include "core/error.h"
#include "core/render_harness.h"

#ifdef DVRX_WITH_MPI
#include <mpi.h>
#endif

namespace dvrx::mpi {

bool built() {
#ifdef DVRX_WITH_MPI
    return true;
#else
    return false;
#endif
}

bool launchedByMpirun() {
    return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") ||
           std::getenv("PMI_RANK");
}

namespace {
int g_rank = 0, g_size = 1;
bool g_initialised = false;
} // namespace

Session::Session(int& argc, char**& argv) {
#ifdef DVRX_WITH_MPI
    if (!launchedByMpirun())
        return;
    int provided = 0;
    MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &g_size);
    g_initialised = true;
#else
    (void)argc;
    (void)argv;
#endif
}

Session::~Session() {
#ifdef DVRX_WITH_MPI
    if (g_initialised)
        MPI_Finalize();
#endif
    g_initialised = false;
    g_rank = 0;
    g_size = 1;
}

int rank() {
    return g_rank;
}
int size() {
    return g_size;
}

void agree(const std::function<void()>& step) {
    if (!distributed()) {
        step();
        return;
    }
    std::string message;
    bool failed = false;
    int cancelled = 0; // Ctrl-C or SIGTERM (mpirun forwards them): every rank stops as cancelled
    try {
        step();
    } catch (const Cancelled&) {
        failed = true;
        cancelled = 1;
    } catch (const InputError& e) {
        failed = true;
        message = e.message();
    } catch (const std::bad_alloc&) {
        failed = true;
        message = "out of memory (lower --max-voxels/--max-pixels or the size)";
    } catch (const std::exception& e) {
        failed = true;
        message = e.what();
    }
#ifdef DVRX_WITH_MPI
    // The lowest failing rank (size() when none), then its message to everyone.
    int mine = failed ? rank() : size(), first = size();
    MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    if (first == size())
        return;
    int info[2] = {int(message.size()), cancelled};
    MPI_Bcast(info, 2, MPI_INT, first, MPI_COMM_WORLD);
    if (info[1])
        throw Cancelled();
    message.resize(size_t(info[0]));
    MPI_Bcast(message.data(), info[0], MPI_CHAR, first, MPI_COMM_WORLD);
    throw InputError("", "", "", message);
#else
    if (cancelled)
        throw Cancelled();
    if (failed)
        throw InputError("", "", "", message);
#endif
}

Compositing compositingFromEnv() {
    const char* v = std::getenv("DVRX_MPI_COMPOSITE");
    return v && std::string(v) == "gather" ? Compositing::Gather : Compositing::Reduce;
}

void checkDistributable(const RenderOptions& opt) {
    if (opt.spp != 1)
        throw InputError("", "--spp", std::to_string(opt.spp),
                         "a distributed render (mpirun) takes one ray per pixel (the box filter "
                         "of sub-pixel rays does not commute with compositing regions)");
}

namespace {

#ifdef DVRX_WITH_MPI
/// MPI_COMM_WORLD with its ranks in visibility order (`order`: regions front to back, region r
/// = rank r), and the position of world rank 0 in it.
struct OrderedComm {
    MPI_Comm comm = MPI_COMM_NULL;
    int rootPosition = 0;
    explicit OrderedComm(const std::vector<int>& order) {
        int position = 0;
        for (size_t k = 0; k < order.size(); ++k) {
            if (order[k] == rank())
                position = int(k);
            if (order[k] == 0)
                rootPosition = int(k);
        }
        MPI_Comm_split(MPI_COMM_WORLD, 0, position, &comm);
    }
    ~OrderedComm() { MPI_Comm_free(&comm); }
    OrderedComm(const OrderedComm&) = delete;
    OrderedComm& operator=(const OrderedComm&) = delete;
};

/// A contiguous datatype of `count` elements of `type` and a non-commutative operator over it
/// (MPI applies it in rank order: invec is in front of inoutvec), freed together.
struct PixelOp {
    MPI_Datatype pixel = MPI_DATATYPE_NULL;
    MPI_Op op = MPI_OP_NULL;
    PixelOp(int count, MPI_Datatype type, MPI_User_function* fn) {
        MPI_Type_contiguous(count, type, &pixel);
        MPI_Type_commit(&pixel);
        MPI_Op_create(fn, 0, &op);
    }
    ~PixelOp() {
        MPI_Op_free(&op);
        MPI_Type_free(&pixel);
    }
    PixelOp(const PixelOp&) = delete;
    PixelOp& operator=(const PixelOp&) = delete;
};

void overOp(void* in, void* inout, int* len, MPI_Datatype*) {
    overInto(static_cast<const float*>(in), static_cast<float*>(inout), size_t(*len));
}
void frontOp(void* in, void* inout, int* len, MPI_Datatype*) {
    frontInto(static_cast<const double*>(in), static_cast<double*>(inout), size_t(*len));
}
void metricsOp(void* in, void* inout, int* len, MPI_Datatype*) {
    metricsInto(static_cast<const float*>(in), static_cast<float*>(inout), size_t(*len));
}
#endif

} // namespace

LayeredImage compositeOver(const LayeredImage& partial, const std::vector<int>& order,
                           Compositing how) {
    const int w = partial.width(), h = partial.height();
    const size_t n = partial.pixelCount();
    const std::vector<float> mine = interleavedRgba(partial);
    std::vector<float> result;
#ifdef DVRX_WITH_MPI
    if (distributed()) {
        if (how == Compositing::Gather) {
            std::vector<float> all(rank() == 0 ? 4 * n * size_t(size()) : 0);
            MPI_Gather(mine.data(), int(4 * n), MPI_FLOAT, all.data(), int(4 * n), MPI_FLOAT, 0,
                       MPI_COMM_WORLD);
            if (rank() == 0) {
                // Back to front: acc = region ∘ acc, from the last region to the first.
                result.assign(all.begin() + ptrdiff_t(4 * n * size_t(order.back())),
                              all.begin() + ptrdiff_t(4 * n * size_t(order.back() + 1)));
                for (size_t k = order.size() - 1; k-- > 0;)
                    overInto(all.data() + 4 * n * size_t(order[k]), result.data(), n);
            }
        } else {
            const OrderedComm ordered(order);
            const PixelOp op(4, MPI_FLOAT, overOp);
            result.assign(rank() == 0 ? 4 * n : 0, 0.0f);
            MPI_Reduce(mine.data(), result.data(), int(n), op.pixel, op.op, ordered.rootPosition,
                       ordered.comm);
        }
    } else {
        result = mine;
    }
#else
    (void)order;
    (void)how;
    result = mine;
#endif
    if (rank() != 0)
        return LayeredImage(w, h);
    return rgbaImage(result, w, h);
}

std::vector<double> frontOf(std::vector<double> mine, const std::vector<int>& order) {
#ifdef DVRX_WITH_MPI
    if (distributed()) {
        const OrderedComm ordered(order);
        const PixelOp op(2, MPI_DOUBLE, frontOp);
        std::vector<double> front(mine.size(), 0.0);
        const int pixels = int(mine.size() / 2);
        MPI_Exscan(mine.data(), front.data(), pixels, op.pixel, op.op, ordered.comm);
        int position = 0;
        MPI_Comm_rank(ordered.comm, &position);
        if (position == 0)
            std::fill(front.begin(), front.end(), 0.0); // nothing in front of the first
        return front;
    }
#endif
    (void)order;
    std::fill(mine.begin(), mine.end(), 0.0);
    return mine;
}

std::vector<float> combineMetrics(const std::vector<float>& mine, const std::vector<int>& order) {
#ifdef DVRX_WITH_MPI
    if (distributed()) {
        const OrderedComm ordered(order);
        const PixelOp op(kMetricCount, MPI_FLOAT, metricsOp);
        std::vector<float> result(rank() == 0 ? mine.size() : 0, 0.0f);
        MPI_Reduce(mine.data(), result.data(), int(mine.size() / size_t(kMetricCount)), op.pixel,
                   op.op, ordered.rootPosition, ordered.comm);
        return result;
    }
#endif
    (void)order;
    return mine;
}

VertexBox regionBox(const CellWindow& window, glm::ivec3 dims) {
    VertexBox box;
    for (int a = 0; a < 3; ++a) {
        box.lo[a] = std::clamp(window.lo[a], 0, dims[a] - 1);
        box.hi[a] = std::max(box.lo[a] + 1, std::min(window.hi[a], dims[a] - 1) + 1);
    }
    return box;
}

bool regionsSuffice(const ComparisonNeeds& needs) {
    return !needs.agreement && !needs.similarity && !needs.probes && !needs.contributions &&
           needs.spp == 1;
}

VolumeRegion regionRead() {
    VolumeRegion region;
    region.box = [](glm::ivec3 dims) {
        return regionBox(decompose(dims - 1, size()).regions[size_t(rank())], dims);
    };
    region.combine = [](std::exception_ptr error, std::pair<float, float> range) {
        agree([&] {
            if (error)
                std::rethrow_exception(error);
        });
#ifdef DVRX_WITH_MPI
        if (distributed()) {
            float lo = range.first, hi = range.second;
            MPI_Allreduce(&range.first, &lo, 1, MPI_FLOAT, MPI_MIN, MPI_COMM_WORLD);
            MPI_Allreduce(&range.second, &hi, 1, MPI_FLOAT, MPI_MAX, MPI_COMM_WORLD);
            range = {lo, hi};
        }
#endif
        return range;
    };
    region.hashWhole = rank() == 0;
    return region;
}

std::vector<RankMemory> gatherMemory(int64_t storedBytes) {
    struct rusage usage {};
    getrusage(RUSAGE_SELF, &usage);
    const int64_t mine[2] = {int64_t(usage.ru_maxrss) * 1024, storedBytes}; // ru_maxrss: KiB
    std::vector<int64_t> all(2 * size_t(size()), 0);
#ifdef DVRX_WITH_MPI
    if (distributed())
        MPI_Gather(mine, 2, MPI_INT64_T, all.data(), 2, MPI_INT64_T, 0, MPI_COMM_WORLD);
    else
#endif
        std::copy(mine, mine + 2, all.begin());
    if (rank() != 0)
        return {};
    std::vector<RankMemory> out(static_cast<size_t>(size()));
    for (size_t r = 0; r < out.size(); ++r)
        out[r] = {all[2 * r], all[2 * r + 1]};
    return out;
}

RenderResult renderDistributed(const AlgorithmInfo& algo, const Volume& volume,
                               const Camera& camera, const RenderOptions& opt, Compositing how) {
    if (!distributed())
        return algo.render(volume, camera, opt);
    checkDistributable(opt);
    const auto renderStart = std::chrono::steady_clock::now();
    const Decomposition d = decompose(volume.grid.cellDims(), size());
    const Volume region{volume.grid, volume.tf, d.regions[size_t(rank())]};
    // A region grid (regionRead) must hold the vertices of this rank's cells.
    const VertexBox need = regionBox(region.window, volume.grid.dims());
    const VertexBox& have = volume.grid.storedBox();
    DVRX_CHECK(glm::all(glm::lessThanEqual(have.lo, need.lo)) &&
               glm::all(glm::greaterThanEqual(have.hi, need.hi)));
    const std::vector<int> order = d.visibilityOrder(volume.grid, camera);
    // Pass 1: the region's partial image (and, for the metrics, its float64 A and I).
    RenderOptions imageOpt = opt;
    imageOpt.metrics = MetricSet::none();
    std::vector<double> exact;
    if (!opt.metrics.empty())
        imageOpt.exactAlphaOut = &exact;
    RenderResult result;
    agree([&] { result = algo.render(region, camera, imageOpt); });
    const double regionSeconds = result.seconds;
    // Pass 2 (metrics): the opacity in front of the region (an exclusive scan in visibility
    // order), the region's share of each pixel's metrics with it, combined in order.
    std::vector<float> metrics;
    MetricSet measured = opt.metrics;
    double metricSeconds = 0;
    if (!opt.metrics.empty()) {
        measured.insert(Metric::NCells); // the combination needs each region's count
        const std::vector<double> front = frontOf(exact, order);
        RenderOptions metricOpt = opt;
        metricOpt.metrics = measured;
        metricOpt.metricFront = &front;
        RenderResult m;
        agree([&] { m = algo.render(region, camera, metricOpt); });
        metricSeconds = m.seconds;
        metrics = combineMetrics(metricRecords(m.image, measured), order);
    }
    // The wait for the slowest region, then the compositing alone (docs/distributed.md).
    const auto waitStart = std::chrono::steady_clock::now();
#ifdef DVRX_WITH_MPI
    MPI_Barrier(MPI_COMM_WORLD);
#endif
    const auto start = std::chrono::steady_clock::now();
    LayeredImage image = compositeOver(result.image, order, how);
    const double composite =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (rank() == 0 && !opt.metrics.empty())
        addMetricChannels(image, metrics, opt.metrics);
    result.image = std::move(image);
    result.stats["ranks"] = double(size());
    result.stats["composite_seconds"] = composite;
    result.stats["wait_seconds"] = std::chrono::duration<double>(start - waitStart).count();
    result.stats["region_cells"] = double(windowCells(region.window));
    result.stats["region_render_seconds"] = regionSeconds;
    if (!opt.metrics.empty())
        result.stats["region_metric_seconds"] = metricSeconds;
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - renderStart).count();
    return result;
}

namespace {
#ifdef DVRX_WITH_MPI
void broadcastString(std::string& text) {
    int length = int(text.size());
    MPI_Bcast(&length, 1, MPI_INT, 0, MPI_COMM_WORLD);
    text.resize(size_t(length));
    MPI_Bcast(text.data(), length, MPI_CHAR, 0, MPI_COMM_WORLD);
}
#endif
} // namespace

void broadcastResult(RenderResult& result) {
#ifdef DVRX_WITH_MPI
    if (!distributed())
        return;
    int header[3] = {result.image.width(), result.image.height(), 0};
    std::vector<std::string> names = result.image.channelNames();
    header[2] = int(names.size());
    MPI_Bcast(header, 3, MPI_INT, 0, MPI_COMM_WORLD);
    names.resize(size_t(header[2]));
    LayeredImage image(header[0], header[1]);
    for (std::string& name : names) {
        broadcastString(name);
        std::vector<float>& ch = image.addChannel(name);
        if (rank() == 0)
            ch = result.image.channel(name);
        MPI_Bcast(ch.data(), int(ch.size()), MPI_FLOAT, 0, MPI_COMM_WORLD);
    }
    if (rank() != 0)
        result.image = std::move(image);
    int stats = int(result.stats.size());
    MPI_Bcast(&stats, 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<std::pair<std::string, double>> entries(result.stats.begin(), result.stats.end());
    entries.resize(size_t(stats));
    for (auto& [key, value] : entries) {
        broadcastString(key);
        MPI_Bcast(&value, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    }
    result.stats = std::map<std::string, double>(entries.begin(), entries.end());
    MPI_Bcast(&result.seconds, 1, MPI_DOUBLE, 0, MPI_COMM_WORLD);
#else
    (void)result;
#endif
}

AlgorithmRegistry distributedRegistry(const AlgorithmRegistry& base) {
    AlgorithmRegistry out = base;
    if (!distributed())
        return out;
    for (const AlgorithmInfo& info : base.all()) {
        if (!info.built())
            continue;
        out.provide(info.name, [info](const Volume& volume, const Camera& camera,
                                      const RenderOptions& opt) {
            if (opt.segmentVisitor || opt.spp != 1) {
                // The whole volume on every rank: a region grid does not hold it.
                DVRX_CHECK(volume.grid.storesAll());
                return info.render(volume, camera, opt);
            }
            RenderResult r = renderDistributed(info, volume, camera, opt, compositingFromEnv());
            broadcastResult(r);
            return r;
        });
    }
    return out;
}

} // namespace dvrx::mpi
