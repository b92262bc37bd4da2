#pragma once
/// \file distributed.h
/// Data-parallel rendering over MPI (docs/distributed.md): the process's MPI session, errors
/// that stop every rank alike, and a render whose ranks each composite one region of a k-d
/// decomposition (mpi/decomposition.h), combined in visibility order with MPI collectives.
///
/// The same API is there without MPI (the build without libopenmpi-dev): one process, rank 0
/// of 1, and renderDistributed() is the plain render.

#include <functional>
#include <string>

#include "core/algorithm.h"
#include "core/camera.h"
#include "core/volume.h"
#include "io/volume_io.h"
#include "mpi/decomposition.h"

namespace dvrx::mpi {

/// True when dvrx was built with MPI.
bool built();
/// True when this process was started by mpirun / an MPI launcher (OMPI_COMM_WORLD_SIZE,
/// PMIX_RANK or PMI_RANK in the environment).
bool launchedByMpirun();

/// Initialises MPI when built with it and launched by mpirun (otherwise nothing: plain runs
/// stay as they are), finalises it on destruction. One per process, in main().
class Session {
public:
    Session(int& argc, char**& argv);
    ~Session();
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;
};

int rank(); ///< this process's rank in MPI_COMM_WORLD (0 without MPI)
int size(); ///< number of ranks (1 without MPI)
/// True when more than one rank renders (size() > 1).
inline bool distributed() {
    return size() > 1;
}

/// Run `step` on every rank, then agree: when it threw InputError (or any std::exception) on
/// some rank, every rank throws the same InputError, the message of the lowest such rank,
/// instead of some ranks going on into a collective the others never reach; when the lowest
/// failing rank was cancelled (Ctrl-C, SIGTERM), every rank throws Cancelled. Collective.
void agree(const std::function<void()>& step);

/// How the partial images are combined (docs/distributed.md, "Compositing").
enum class Compositing {
    Reduce, ///< MPI_Reduce with a non-commutative over operator on a communicator in
            ///< visibility order (log N steps)
    Gather, ///< MPI_Gather of every partial to rank 0, which composites them in order
};

/// DVRX_MPI_COMPOSITE=gather in the environment: Gather; otherwise Reduce (the measured
/// choice, docs/distributed.md).
Compositing compositingFromEnv();

/// Throws InputError when `opt` asks for something a distributed render does not do (--spp
/// above 1), naming the option.
void checkDistributable(const RenderOptions& opt);

/// Render `volume` with `algo` on every rank: rank r composites only the cells of region r of
/// decompose(cellDims, size()), every rank the whole image; the partial (C, A) are combined in
/// the decomposition's visibility order. With metrics, a second pass renders each region's
/// share of them with the opacity in front of it (frontOf), and the shares are combined in
/// order (combineMetrics). Rank 0's result holds the image; its stats are its
/// own render's plus "ranks", "region_cells", "wait_seconds" (the barrier: the slowest rank) and
/// "composite_seconds", its seconds the whole distributed render. Other ranks: no image.
/// Collective; errors as agree().
RenderResult renderDistributed(const AlgorithmInfo& algo, const Volume& volume,
                               const Camera& camera, const RenderOptions& opt,
                               Compositing how = Compositing::Reduce);

/// The vertices a renderer reads for the cells of `window` in a grid of `dims` vertices: the
/// window's cells and their far vertex layer (the layer shared with each neighbouring region),
/// clamped to the grid; at least one vertex per axis for an empty window.
VertexBox regionBox(const CellWindow& window, glm::ivec3 dims);

/// What this rank reads of the scene's volume for a distributed render (io/volume_io.h): the
/// regionBox of its region of decompose(cellDims, size()), the whole volume's value range
/// agreed over the ranks (agree, then MPI_Allreduce of min and max), rank 0 hashing the whole
/// payload for the provenance. Collective in its combine step.
VolumeRegion regionRead();

/// What a comparison asks for beyond its two images and their metrics, as far as reading
/// regions goes (`dvrx compare`, docs/distributed.md).
struct ComparisonNeeds {
    bool agreement = false;     ///< agree.* layers
    bool similarity = false;    ///< sim.* layers
    bool probes = false;        ///< pixel probes (the report)
    bool contributions = false; ///< contribution volumes
    int spp = 1;                ///< sub-pixel rays per axis
};
/// Whether each rank may read only its region (regionRead) for such a comparison: when every
/// render of it is distributed. Agreement, similarity, probes and contribution volumes stream
/// segments, and --spp above 1 sub-pixel rays, over the whole volume on every rank.
bool regionsSuffice(const ComparisonNeeds& needs);

/// One rank's memory, gathered at rank 0 for `--json` (docs/distributed.md, "Measured").
struct RankMemory {
    int64_t peakRssBytes = 0; ///< getrusage(RUSAGE_SELF).ru_maxrss
    int64_t storedBytes = 0;  ///< the rank's grid samples (float32 of its stored box)
};
/// Every rank's RankMemory, by rank, on rank 0 (empty elsewhere); MPI_Gather. Collective.
/// Without distributed(): this process's alone.
std::vector<RankMemory> gatherMemory(int64_t storedBytes);

/// The opacity and intensity in front of this rank's region per pixel: the exclusive scan,
/// in `order`, of every rank's (A, I) (2 doubles a pixel, frontInto). Collective.
std::vector<double> frontOf(std::vector<double> mine, const std::vector<int>& order);
/// Every rank's metric records (metricRecords) combined in `order` (metricsInto): the
/// result on rank 0. Collective.
std::vector<float> combineMetrics(const std::vector<float>& mine, const std::vector<int>& order);

/// `base` with every built algorithm rendering distributed (renderDistributed) and its result
/// sent from rank 0 to every rank (broadcastResult), so that a caller rendering through the
/// catalogue (crossval::compare) runs alike on every rank and meets the same collectives.
/// Renders with a segment visitor or --spp above 1 (probes, agree.*, contribution volumes)
/// render the whole volume on every rank instead. Without distributed(): `base` as it is.
AlgorithmRegistry distributedRegistry(const AlgorithmRegistry& base);
/// Rank 0's result (image channels, stats, seconds) onto every rank. Collective.
void broadcastResult(RenderResult& result);

/// The compositing of `partial` images over the ranks, in `order` (region indices front to
/// back, region r = rank r): the R, G, B, A of the result on rank 0. Collective.
LayeredImage compositeOver(const LayeredImage& partial, const std::vector<int>& order,
                           Compositing how);

} // namespace dvrx::mpi
