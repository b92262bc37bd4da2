#include "serve/jobs.h"

#include <algorithm>

#include "core/error.h"

namespace dvrx::serve {

void ResultCache::put(std::shared_ptr<StoredResult> r) {
    std::lock_guard lock(m_mutex);
    for (auto it = m_lru.begin(); it != m_lru.end(); ++it)
        if ((*it)->key == r->key) {
            m_bytes -= (*it)->bytes;
            m_lru.erase(it);
            break;
        }
    m_bytes += r->bytes;
    m_lru.push_front(std::move(r));
    // Keep at least the newest result, even when it alone is over the budget.
    while (m_lru.size() > 1 && m_bytes > m_maxBytes) {
        m_bytes -= m_lru.back()->bytes;
        m_lru.pop_back();
    }
}

std::shared_ptr<StoredResult>
ResultCache::findIf(const std::function<bool(const StoredResult&)>& match) {
    std::lock_guard lock(m_mutex);
    for (auto it = m_lru.begin(); it != m_lru.end(); ++it)
        if (match(**it)) {
            m_lru.splice(m_lru.begin(), m_lru, it); // now the most recently used
            return m_lru.front();
        }
    return nullptr;
}

std::shared_ptr<StoredResult> ResultCache::byId(const std::string& id) {
    return findIf([&](const StoredResult& r) { return r.id == id; });
}

std::shared_ptr<StoredResult> ResultCache::byKey(const std::string& key) {
    return findIf([&](const StoredResult& r) { return r.key == key; });
}

int64_t ResultCache::bytes() const {
    std::lock_guard lock(m_mutex);
    return m_bytes;
}

const char* jobStatusName(JobStatus s) {
    switch (s) {
    case JobStatus::Queued:
        return "queued";
    case JobStatus::Running:
        return "running";
    case JobStatus::Done:
        return "done";
    case JobStatus::Failed:
        return "failed";
    case JobStatus::Cancelled:
        return "cancelled";
    }
    return "?";
}

JobStatus Job::currentStatus() const {
    std::lock_guard lock(mutex);
    return status;
}

bool Job::finished() const {
    const JobStatus s = currentStatus();
    return s == JobStatus::Done || s == JobStatus::Failed || s == JobStatus::Cancelled;
}

nlohmann::json Job::toJson() const {
    std::lock_guard lock(mutex);
    nlohmann::json j{{"id", id}, {"status", jobStatusName(status)}, {"request", request}};
    double p = status == JobStatus::Done ? 1.0 : 0.0;
    if (status == JobStatus::Running && progress)
        p = std::clamp(double(progress->count()) / double(std::max<int64_t>(total, 1)), 0.0, 0.99);
    j["progress"] = p;
    if (!error.empty()) {
        j["error"] = error;
        j["field"] = field;
    }
    if (!resultId.empty())
        j["result"] = resultId;
    if (status == JobStatus::Done || status == JobStatus::Failed)
        j["seconds"] = seconds;
    return j;
}

JobQueue::JobQueue(int workers, int maxQueued, JobRunner runner)
    : m_runner(std::move(runner)), m_maxQueued(maxQueued) {
    for (int i = 0; i < std::max(workers, 1); ++i)
        m_workers.emplace_back([this] { work(); });
}

JobQueue::~JobQueue() {
    {
        std::lock_guard lock(m_mutex);
        m_stopping = true;
        for (auto& [id, job] : m_jobs)
            job->cancel.cancel();
    }
    m_wake.notify_all();
    for (auto& t : m_workers)
        t.join();
}

std::string JobQueue::nextId() {
    std::lock_guard lock(m_mutex);
    return "j" + std::to_string(m_nextId++);
}

void JobQueue::keep(const std::shared_ptr<Job>& job) {
    // Called with m_mutex held. The newest 512 jobs are kept; older finished ones are dropped.
    m_jobs[job->id] = job;
    m_jobOrder.push_back(job->id);
    while (m_jobOrder.size() > 512) {
        auto it = m_jobs.find(m_jobOrder.front());
        if (it != m_jobs.end() && !it->second->finished())
            break;
        if (it != m_jobs.end())
            m_jobs.erase(it);
        m_jobOrder.pop_front();
    }
}

bool JobQueue::submit(const std::shared_ptr<Job>& job) {
    {
        std::lock_guard lock(m_mutex);
        if (int(m_queue.size()) >= m_maxQueued)
            return false;
        m_queue.push_back(job);
        keep(job);
    }
    m_wake.notify_one();
    return true;
}

void JobQueue::record(const std::shared_ptr<Job>& job) {
    std::lock_guard lock(m_mutex);
    keep(job);
}

std::shared_ptr<Job> JobQueue::find(const std::string& id) const {
    std::lock_guard lock(m_mutex);
    const auto it = m_jobs.find(id);
    return it == m_jobs.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<Job>> JobQueue::list() const {
    std::lock_guard lock(m_mutex);
    std::vector<std::shared_ptr<Job>> out;
    for (const auto& id : m_jobOrder)
        if (auto it = m_jobs.find(id); it != m_jobs.end())
            out.push_back(it->second);
    return out;
}

int JobQueue::queued() const {
    std::lock_guard lock(m_mutex);
    return int(m_queue.size());
}

void JobQueue::cancel(const std::string& id) {
    std::shared_ptr<Job> job = find(id);
    if (!job)
        return;
    job->cancel.cancel();
    std::lock_guard lock(m_mutex);
    const auto it = std::find(m_queue.begin(), m_queue.end(), job);
    if (it != m_queue.end()) {
        m_queue.erase(it);
        std::lock_guard jl(job->mutex);
        job->status = JobStatus::Cancelled;
    }
}

void JobQueue::work() {
    for (;;) {
        std::shared_ptr<Job> job;
        {
            std::unique_lock lock(m_mutex);
            m_wake.wait(lock, [&] { return m_stopping || !m_queue.empty(); });
            if (m_stopping)
                return;
            job = m_queue.front();
            m_queue.pop_front();
            std::lock_guard jl(job->mutex);
            job->status = JobStatus::Running;
        }
        const auto start = std::chrono::steady_clock::now();
        JobStatus end = JobStatus::Done;
        std::string error, field, resultId;
        try {
            if (job->cancel.cancelled())
                throw Cancelled();
            resultId = m_runner(*job)->id;
        } catch (const Cancelled&) {
            end = JobStatus::Cancelled;
        } catch (const InputError& e) {
            end = JobStatus::Failed;
            error = e.message();
            field = e.field();
        } catch (const std::bad_alloc&) {
            end = JobStatus::Failed;
            error = "out of memory (lower the image size or use a smaller volume)";
        } catch (const std::exception& e) {
            end = JobStatus::Failed;
            error = e.what();
        }
        std::lock_guard jl(job->mutex);
        job->status = end;
        job->error = error;
        job->field = field;
        job->resultId = resultId;
        job->seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        job->scene.reset(); // the result keeps what it needs
    }
}

} // namespace dvrx::serve
