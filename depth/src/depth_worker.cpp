#include "mdevio/depth/depth_worker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

namespace mdevio::depth {
namespace {

struct Request {
  int64_t t_ns = 0;
  cv::Mat image;  // the worker's own copy
};

constexpr int64_t kNoTime = std::numeric_limits<int64_t>::min();

}  // namespace

void DepthWorkerOptions::Validate() const {
  if (queue_capacity < 1)
    throw std::invalid_argument("DepthWorkerOptions.queue_capacity must be >= 1, got " +
                                std::to_string(queue_capacity));
  if (!std::isfinite(latency_s))
    throw std::invalid_argument("DepthWorkerOptions.latency_s must be finite (< 0: the provider's)");
}

double DepthWorkerStats::UsableMapShare(int64_t frames) const {
  if (frames <= 0) return 0.0;
  return static_cast<double>(delivered_usable) / static_cast<double>(frames);
}

// What the producer and the worker thread share. One mutex for all of it: the critical sections
// are a few pointer moves, and one lock leaves no lock order to get wrong.
struct DepthWorker::Shared {
  std::mutex mu;
  std::condition_variable work_cv;  // worker waits: a job or stop
  std::condition_variable done_cv;  // producer waits (offline TakeReady): a result
  bool stop = false;
  // kLive: the bounded pending queue; kOffline: requests started in dataset time, in start order.
  std::deque<Request> jobs;
  std::deque<DepthPrediction> results;  // finished, not yet taken, in start order
  DepthWorkerStats stats;
  std::vector<double> compute_ms;  // every completed Predict, for the mean and p95
  std::thread thread;
};

// kOffline's dataset-time server. Touched by the producer thread only, so it needs no lock.
struct DepthWorker::Schedule {
  int64_t now = kNoTime;             // the latest time passed to Submit or TakeReady
  int64_t server_free_at = kNoTime;  // dataset time at which the request in service is usable
  std::deque<Request> pending;       // waiting for the server, oldest first
  std::deque<int64_t> usable_t_ns;   // started, not yet returned, in start order
};

DepthWorker::DepthWorker(std::unique_ptr<DepthProvider> provider,
                         const DepthWorkerOptions& options)
    : options_(options), provider_(std::move(provider)), shared_(std::make_unique<Shared>()) {
  if (!provider_) throw std::invalid_argument("DepthWorker: provider is null");
  options_.Validate();
  const double latency_s = options_.latency_s >= 0 ? options_.latency_s : provider_->latency_s();
  if (!std::isfinite(latency_s) || latency_s < 0)
    throw std::invalid_argument("DepthWorker: provider " + provider_->name() +
                                " has an invalid latency_s " + std::to_string(latency_s));
  if (options_.mode == DepthWorkerMode::kOffline) {
    latency_ns_ = std::llround(latency_s * 1e9);
    shared_->stats.simulated_latency_s = latency_s;
    schedule_ = std::make_unique<Schedule>();
  }
  if (options_.mode != DepthWorkerMode::kSynchronous)
    shared_->thread = std::thread(&DepthWorker::Run, this);
}

DepthWorker::~DepthWorker() { Stop(); }

void DepthWorker::Stop() {
  if (stopped_) return;
  stopped_ = true;
  {
    std::lock_guard<std::mutex> lock(shared_->mu);
    shared_->stop = true;
    shared_->jobs.clear();  // free the image copies now, not after the running Predict
  }
  shared_->work_cv.notify_all();
  if (shared_->thread.joinable()) shared_->thread.join();
  std::lock_guard<std::mutex> lock(shared_->mu);
  shared_->results.clear();
  if (schedule_) {
    schedule_->pending.clear();
    schedule_->usable_t_ns.clear();
  }
}

DepthPrediction DepthWorker::Compute(const cv::Mat& image, int64_t t_ns) {
  const auto t0 = std::chrono::steady_clock::now();
  DepthPrediction p;
  bool threw = false;
  // Whatever the provider does, the worker thread must survive it and the frame must get an
  // answer: an exception becomes an empty map with the reason.
  try {
    p = provider_->Predict(image, t_ns);
    if (p.map.empty() && p.error.empty()) p.error = provider_->name() + ": empty map";
  } catch (const std::exception& e) {
    threw = true;
    p = DepthPrediction{};
    p.error = e.what();
    if (p.error.empty()) p.error = provider_->name() + ": exception without a message";
  } catch (...) {
    threw = true;
    p = DepthPrediction{};
    p.error = provider_->name() + ": unknown exception";
  }
  p.t_ns = t_ns;  // the tag is the worker's: the frame this map was computed from
  p.compute_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::lock_guard<std::mutex> lock(shared_->mu);
  DepthWorkerStats& s = shared_->stats;
  ++s.completed;
  if (threw) {
    ++s.failed;
  } else if (p.map.empty()) {
    ++s.empty_maps;
  }
  shared_->compute_ms.push_back(p.compute_ms);
  return p;
}

void DepthWorker::Run() {
  std::unique_lock<std::mutex> lock(shared_->mu);
  for (;;) {
    shared_->work_cv.wait(lock, [&] { return shared_->stop || !shared_->jobs.empty(); });
    if (shared_->stop) return;
    Request r = std::move(shared_->jobs.front());
    shared_->jobs.pop_front();
    if (options_.mode == DepthWorkerMode::kLive) ++shared_->stats.started;
    lock.unlock();
    DepthPrediction p = Compute(r.image, r.t_ns);
    r.image.release();
    lock.lock();
    if (shared_->stop) return;  // discarded: nobody will take it
    shared_->results.push_back(std::move(p));
    lock.unlock();
    shared_->done_cv.notify_all();
    lock.lock();
  }
}

void DepthWorker::AdvanceOffline(int64_t t_ns) {
  Schedule& s = *schedule_;
  // Every pending request whose start moment (the server freeing) is at or before t_ns starts
  // now, in order; the server is busy `latency` per request in dataset time.
  while (!s.pending.empty() && s.server_free_at <= t_ns) {
    Request r = std::move(s.pending.front());
    s.pending.pop_front();
    const int64_t start = std::max(s.server_free_at, r.t_ns);
    s.server_free_at = start + latency_ns_;
    s.usable_t_ns.push_back(s.server_free_at);
    {
      std::lock_guard<std::mutex> lock(shared_->mu);
      shared_->jobs.push_back(std::move(r));
      ++shared_->stats.started;
    }
    shared_->work_cv.notify_one();
  }
  s.now = t_ns;
}

void DepthWorker::Submit(const cv::Mat& image, int64_t t_ns) {
  if (stopped_) throw std::logic_error("DepthWorker::Submit after Stop");
  if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_8UC3))
    throw std::invalid_argument("DepthWorker::Submit: image must be a non-empty CV_8UC1 or "
                                "CV_8UC3 (frame t_ns " + std::to_string(t_ns) + ")");
  if (last_submit_t_ns_ != kNoTime && t_ns <= last_submit_t_ns_)
    throw std::invalid_argument("DepthWorker::Submit: t_ns " + std::to_string(t_ns) +
                                " not after the previous frame's " +
                                std::to_string(last_submit_t_ns_));
  if (schedule_ && t_ns < schedule_->now)
    throw std::invalid_argument("DepthWorker::Submit: t_ns " + std::to_string(t_ns) +
                                " before the dataset time already reached, " +
                                std::to_string(schedule_->now));
  last_submit_t_ns_ = t_ns;
  Request r{t_ns, image.clone()};

  if (options_.mode == DepthWorkerMode::kSynchronous) {
    {
      std::lock_guard<std::mutex> lock(shared_->mu);
      ++shared_->stats.submitted;
      ++shared_->stats.started;
    }
    DepthPrediction p = Compute(r.image, r.t_ns);
    std::lock_guard<std::mutex> lock(shared_->mu);
    shared_->results.push_back(std::move(p));
    return;
  }

  if (options_.mode == DepthWorkerMode::kLive) {
    {
      std::lock_guard<std::mutex> lock(shared_->mu);
      ++shared_->stats.submitted;
      if (static_cast<int>(shared_->jobs.size()) >= options_.queue_capacity) {
        shared_->jobs.pop_front();  // latest wins
        ++shared_->stats.dropped;
      }
      shared_->jobs.push_back(std::move(r));
    }
    shared_->work_cv.notify_one();
    return;
  }

  // kOffline.
  AdvanceOffline(t_ns);
  Schedule& s = *schedule_;
  {
    std::lock_guard<std::mutex> lock(shared_->mu);
    ++shared_->stats.submitted;
  }
  if (s.pending.empty() && (s.server_free_at == kNoTime || s.server_free_at <= t_ns)) {
    s.pending.push_back(std::move(r));
    AdvanceOffline(t_ns);  // starts it at t_ns
    return;
  }
  if (static_cast<int>(s.pending.size()) >= options_.queue_capacity) {
    s.pending.pop_front();
    std::lock_guard<std::mutex> lock(shared_->mu);
    ++shared_->stats.dropped;
  }
  s.pending.push_back(std::move(r));
}

std::vector<DepthPrediction> DepthWorker::TakeReady(int64_t t_ns) {
  std::vector<DepthPrediction> out;
  if (stopped_) return out;
  std::size_t n = 0;  // how many results to take
  if (schedule_) {
    if (t_ns < schedule_->now)
      throw std::invalid_argument("DepthWorker::TakeReady: t_ns " + std::to_string(t_ns) +
                                  " before the dataset time already reached, " +
                                  std::to_string(schedule_->now));
    AdvanceOffline(t_ns);
    std::deque<int64_t>& usable = schedule_->usable_t_ns;
    while (n < usable.size() && usable[n] <= t_ns) ++n;
    usable.erase(usable.begin(), usable.begin() + static_cast<std::ptrdiff_t>(n));
  }
  std::unique_lock<std::mutex> lock(shared_->mu);
  if (schedule_) {
    // Compute catch-up: the results of the requests started first are exactly the first n.
    shared_->done_cv.wait(lock, [&] { return shared_->results.size() >= n; });
  } else {
    n = shared_->results.size();
  }
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(std::move(shared_->results.front()));
    shared_->results.pop_front();
    ++shared_->stats.delivered;
    if (!out.back().map.empty()) ++shared_->stats.delivered_usable;
  }
  return out;
}

DepthWorkerStats DepthWorker::stats() const {
  std::lock_guard<std::mutex> lock(shared_->mu);
  DepthWorkerStats s = shared_->stats;
  const std::vector<double>& ms = shared_->compute_ms;
  if (!ms.empty()) {
    double sum = 0;
    for (double v : ms) sum += v;
    s.compute_ms_mean = sum / static_cast<double>(ms.size());
    std::vector<double> sorted = ms;
    // Nearest-rank p95: the smallest value with at least 95% of the samples at or below it.
    const std::size_t k = static_cast<std::size_t>(
        std::ceil(0.95 * static_cast<double>(sorted.size()))) - 1;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k),
                     sorted.end());
    s.compute_ms_p95 = sorted[k];
  }
  return s;
}

}  // namespace mdevio::depth
