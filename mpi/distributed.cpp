#include "mpi/distributed.h"

#include <chrono>
#include <cstdlib>
#include <exception>
#include <vector>

#include "core/error.h"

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
    try {
        step();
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
    int length = int(message.size());
    MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD);
    message.resize(size_t(length));
    MPI_Bcast(message.data(), length, MPI_CHAR, first, MPI_COMM_WORLD);
    throw InputError("", "", "", message);
#else
    if (failed)
        throw InputError("", "", "", message);
#endif
}

Compositing compositingFromEnv() {
    const char* v = std::getenv("DVRX_MPI_COMPOSITE");
    return v && std::string(v) == "gather" ? Compositing::Gather : Compositing::Reduce;
}

void checkDistributable(const RenderOptions& opt) {
    if (!opt.metrics.empty())
        throw InputError("", "--metrics", opt.metrics.toString(),
                         "a distributed render (mpirun) composites the image only: give "
                         "--metrics none (docs/distributed.md)");
    if (opt.spp != 1)
        throw InputError("", "--spp", std::to_string(opt.spp),
                         "a distributed render (mpirun) takes one ray per pixel (the box filter "
                         "of sub-pixel rays does not commute with compositing regions)");
}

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
            // A communicator whose ranks run in visibility order; MPI_Reduce with a
            // non-commutative operator combines invec (lower rank: in front) ∘ inoutvec.
            int position = 0, rootPosition = 0;
            for (size_t k = 0; k < order.size(); ++k) {
                if (order[k] == rank())
                    position = int(k);
                if (order[k] == 0)
                    rootPosition = int(k);
            }
            MPI_Comm ordered;
            MPI_Comm_split(MPI_COMM_WORLD, 0, position, &ordered);
            MPI_Datatype pixel;
            MPI_Type_contiguous(4, MPI_FLOAT, &pixel);
            MPI_Type_commit(&pixel);
            MPI_Op op;
            MPI_Op_create(
                [](void* in, void* inout, int* len, MPI_Datatype*) {
                    overInto(static_cast<const float*>(in), static_cast<float*>(inout),
                             size_t(*len));
                },
                0, &op);
            result.assign(rank() == 0 ? 4 * n : 0, 0.0f);
            MPI_Reduce(mine.data(), result.data(), int(n), pixel, op, rootPosition, ordered);
            MPI_Op_free(&op);
            MPI_Type_free(&pixel);
            MPI_Comm_free(&ordered);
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

RenderResult renderDistributed(const AlgorithmInfo& algo, const Volume& volume,
                               const Camera& camera, const RenderOptions& opt, Compositing how) {
    if (!distributed())
        return algo.render(volume, camera, opt);
    checkDistributable(opt);
    const auto renderStart = std::chrono::steady_clock::now();
    const Decomposition d = decompose(volume.grid.cellDims(), size());
    const Volume region{volume.grid, volume.tf, d.regions[size_t(rank())]};
    RenderResult result;
    agree([&] { result = algo.render(region, camera, opt); });
    const double regionSeconds = result.seconds;
    // The wait for the slowest region, then the compositing alone (docs/distributed.md).
    const auto waitStart = std::chrono::steady_clock::now();
#ifdef DVRX_WITH_MPI
    MPI_Barrier(MPI_COMM_WORLD);
#endif
    const auto start = std::chrono::steady_clock::now();
    LayeredImage image = compositeOver(result.image, d.visibilityOrder(volume.grid, camera), how);
    const double composite =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.image = std::move(image);
    result.stats["ranks"] = double(size());
    result.stats["composite_seconds"] = composite;
    result.stats["wait_seconds"] = std::chrono::duration<double>(start - waitStart).count();
    result.stats["region_cells"] = double(windowCells(region.window));
    result.stats["region_render_seconds"] = regionSeconds;
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - renderStart).count();
    return result;
}

} // namespace dvrx::mpi
