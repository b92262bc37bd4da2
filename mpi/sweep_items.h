#pragma once
/// \file sweep_items.h
/// `dvrx sweep` under mpirun (docs/sweep.md, "Under mpirun"): the items of a sweep spread over
/// the ranks by dynamic assignment. Rank 0 is the scheduler only: it skips the items done before
/// (sweep::reusableRow), hands out the index of the next item to each rank that asks for one
/// (MPI point-to-point messages), receives the rows and alone keeps the table
/// (sweep::SweepTable: sweep.csv, sweep.json, sweep.svg rewritten atomically after each row).
/// Ranks 1 … N−1 run their items with sweep::runItem, each a whole single-process comparison
/// with the registry given (not mpi::distributedRegistry: an item is never split over ranks),
/// writing its own item folder and its rank in the row.

#include "core/algorithm.h"
#include "sweep/sweep.h"

namespace dvrx::mpi {

/// Run `plan` over every rank (collective; every rank calls it with the same plan and options).
/// With one rank (no mpirun, or -np 1) it is sweep::runSweep over sweep::SequentialItems.
/// Returns, on every rank, rank 0's counts (ran, skipped, failed, bad); the rows on rank 0 only.
/// Errors as agree(): an error on one rank (e.g. an item folder that cannot be written) stops
/// the handing out, and every rank throws the same InputError, or Cancelled on Ctrl-C / SIGTERM
/// (each rank finishes or cancels the item it runs; none is left waiting).
sweep::SweepResult runSweepOverRanks(const AlgorithmRegistry& registry,
                                     const sweep::SweepPlan& plan,
                                     const sweep::SweepOptions& options);

} // namespace dvrx::mpi
