#pragma once
/// \file jobs.h
/// The workbench's jobs (docs/serve.md): a bounded queue of comparisons run by `workers` threads
/// (the renders share TBB's pool), each cancellable through the render harness's CancelToken,
/// and the results they produce, kept in memory LRU by size and looked up by a key of the scene
/// as run, the algorithms and the parameters, so that asking again is instant.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/progress.h"
#include "core/render_harness.h"
#include "crossval/comparison.h"
#include "io/scene.h"

namespace dvrx::serve {

/// A finished comparison, with what the page asks of it.
struct StoredResult {
    std::string id;  ///< "r" + the first 16 hex digits of the key
    std::string key; ///< scene as run + algorithms + parameters
    std::shared_ptr<const Scene> scene;
    crossval::CompareRequest request; ///< as run (no progress or cancel pointers)
    crossval::CompareResult result;   ///< segment streams dropped
    nlohmann::json json;              ///< crossval::toJson + id, command, layer_info, downloads
    std::string command;              ///< the `dvrx compare` line that reproduces it
    int64_t bytes = 0;                ///< what it holds in memory (layers and grid)

    // Files written on demand under the state folder (EXR, report, surfaces).
    std::mutex filesMutex;
    bool reportWritten = false;
};

/// Results by id and key, LRU within a byte budget.
class ResultCache {
public:
    explicit ResultCache(int64_t maxBytes) : m_maxBytes(maxBytes) {}
    void put(std::shared_ptr<StoredResult> r);
    std::shared_ptr<StoredResult> byId(const std::string& id);
    std::shared_ptr<StoredResult> byKey(const std::string& key);
    int64_t bytes() const;

private:
    std::shared_ptr<StoredResult> findIf(const std::function<bool(const StoredResult&)>& match);
    mutable std::mutex m_mutex;
    std::list<std::shared_ptr<StoredResult>> m_lru; ///< most recently used first
    int64_t m_bytes = 0, m_maxBytes;
};

enum class JobStatus { Queued, Running, Done, Failed, Cancelled };
const char* jobStatusName(JobStatus s);

struct Job {
    std::string id;
    nlohmann::json request; ///< the POST body
    std::string key;
    std::shared_ptr<const Scene> scene;
    crossval::CompareRequest compare;
    bool crossval = false; ///< also every reciprocal pair (crossval::validatePair)
    CancelToken cancel;
    std::unique_ptr<Progress> progress; ///< silent; counts the pixels of both runs
    int64_t total = 1;

    mutable std::mutex mutex;
    JobStatus status = JobStatus::Queued;
    std::string error, field, resultId;
    double seconds = 0;
    std::chrono::steady_clock::time_point submitted = std::chrono::steady_clock::now();

    JobStatus currentStatus() const;
    bool finished() const;
    nlohmann::json toJson() const;
};

/// What a job runs: the comparison, turned into a result (the server's function).
using JobRunner = std::function<std::shared_ptr<StoredResult>(Job&)>;

class JobQueue {
public:
    JobQueue(int workers, int maxQueued, JobRunner runner);
    ~JobQueue(); ///< cancels what is left and joins the workers

    /// Queue a job; false when `maxQueued` jobs already wait (the caller answers 429).
    bool submit(const std::shared_ptr<Job>& job);
    /// Register a job that is already finished (a cached result), so GET /api/jobs/ID finds it.
    void record(const std::shared_ptr<Job>& job);
    std::shared_ptr<Job> find(const std::string& id) const;
    std::vector<std::shared_ptr<Job>> list() const;
    /// Cancel a queued or running job; a finished one keeps its status.
    void cancel(const std::string& id);
    std::string nextId();
    int queued() const;

private:
    void work();
    void keep(const std::shared_ptr<Job>& job); ///< the jobs map, bounded (old finished ones go)

    JobRunner m_runner;
    int m_maxQueued;
    mutable std::mutex m_mutex;
    std::condition_variable m_wake;
    std::deque<std::shared_ptr<Job>> m_queue;
    std::map<std::string, std::shared_ptr<Job>> m_jobs;
    std::deque<std::string> m_jobOrder;
    uint64_t m_nextId = 1;
    bool m_stopping = false;
    std::vector<std::thread> m_workers;
};

} // namespace dvrx::serve
