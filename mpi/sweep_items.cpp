#include "mpi/sweep_items.h"

#include <chrono>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "core/error.h"
#include "mpi/distributed.h"

#ifdef DVRX_WITH_MPI
#include <mpi.h>
#endif

namespace dvrx::mpi {

#ifdef DVRX_WITH_MPI
namespace {

// Worker → rank 0: a request for an item, carrying the row of the item it ran before (empty
// text on the first request); or "leaving" when the worker stops on an error or Ctrl-C.
constexpr int kTagRequest = 1901;
constexpr int kTagLeaving = 1902;
// Rank 0 → worker: the index of the item to run, −1 when there is none (or the sweep stops).
constexpr int kTagItem = 1903;

bool sweepCancelled(const sweep::SweepOptions& o) {
    return o.cancel && o.cancel->cancelled();
}

/// Rank 0: the items done before go into the table first; the others are handed out in plan
/// order, each to the first rank that asks. Polls (MPI_Iprobe and a short sleep) instead of a
/// blocking receive, which in Open MPI spins a core the workers need, and so that Ctrl-C is seen.
sweep::SweepResult scheduleItems(const sweep::SweepPlan& plan, const sweep::SweepOptions& o) {
    sweep::SweepTable table(plan, o);
    std::vector<size_t> pending;
    bool stop = false;
    std::exception_ptr error;
    // Whatever fails here (the table cannot be written), every rank still gets its "none left".
    try {
        for (size_t i = 0; i < plan.items.size(); ++i) {
            if (const auto row = sweep::reusableRow(o, plan.items[i]))
                table.add(i, *row, true);
            else
                pending.push_back(i);
        }
    } catch (...) {
        error = std::current_exception();
        stop = true;
    }
    size_t next = 0;
    int active = size() - 1;
    while (active > 0) {
        int flag = 0;
        MPI_Status st;
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
        if (!flag) {
            std::this_thread::sleep_for(std::chrono::microseconds(500));
            continue;
        }
        int count = 0;
        MPI_Get_count(&st, MPI_CHAR, &count);
        std::string text(size_t(count), '\0');
        MPI_Recv(text.data(), count, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD,
                 MPI_STATUS_IGNORE);
        if (st.MPI_TAG == kTagLeaving) {
            --active;
            stop = true;
            continue;
        }
        if (!text.empty() && !error) {
            try {
                const auto j = nlohmann::ordered_json::parse(text);
                table.add(j.at("index").get<size_t>(), j.at("row"), false);
            } catch (...) { // the table could not be written: stop handing out, report it
                error = std::current_exception();
                stop = true;
            }
        }
        stop = stop || sweepCancelled(o);
        const long long reply = stop || next == pending.size() ? -1 : (long long)pending[next++];
        MPI_Send(&reply, 1, MPI_LONG_LONG, st.MPI_SOURCE, kTagItem, MPI_COMM_WORLD);
        active -= reply < 0;
    }
    if (error)
        std::rethrow_exception(error);
    if (sweepCancelled(o))
        throw Cancelled();
    return table.result();
}

/// Ranks 1 … N−1: ask, run, send the row with the next request, until told there is none.
void runItems(const AlgorithmRegistry& registry, const sweep::SweepPlan& plan,
              const sweep::SweepOptions& o) {
    std::string message;
    for (;;) {
        MPI_Send(message.data(), int(message.size()), MPI_CHAR, 0, kTagRequest, MPI_COMM_WORLD);
        long long index = -1;
        MPI_Recv(&index, 1, MPI_LONG_LONG, 0, kTagItem, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (index < 0)
            break;
        try {
            const sweep::ItemRow row = sweep::runItem(registry, plan, size_t(index), o);
            message = nlohmann::ordered_json{{"index", index}, {"row", row}}.dump();
        } catch (...) { // Cancelled, or the folder could not be written: rank 0 stops handing out
            MPI_Send(nullptr, 0, MPI_CHAR, 0, kTagLeaving, MPI_COMM_WORLD);
            throw;
        }
    }
    if (sweepCancelled(o))
        throw Cancelled();
}

} // namespace
#endif

sweep::SweepResult runSweepOverRanks(const AlgorithmRegistry& registry,
                                     const sweep::SweepPlan& plan,
                                     const sweep::SweepOptions& options) {
    if (!distributed()) {
        sweep::SequentialItems source(plan.items.size());
        return sweep::runSweep(registry, plan, options, source);
    }
    sweep::SweepResult result;
#ifdef DVRX_WITH_MPI
    // The folder exists before any rank writes an item into it.
    agree([&] {
        if (rank() == 0)
            sweep::prepareOutDir(options);
    });
    sweep::SweepOptions mine = options;
    mine.rank = rank();
    agree([&] {
        if (rank() == 0)
            result = scheduleItems(plan, mine);
        else
            runItems(registry, plan, mine);
    });
    unsigned long long counts[4] = {result.ran, result.skipped, result.failed, result.bad};
    MPI_Bcast(counts, 4, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
    result.ran = counts[0];
    result.skipped = counts[1];
    result.failed = counts[2];
    result.bad = counts[3];
#endif
    return result;
}

} // namespace dvrx::mpi
