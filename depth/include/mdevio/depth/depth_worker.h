// Runs a DepthProvider off the estimator's thread (paper section 3.1, DESIGN.md "Async worker"):
// the estimator submits frames and takes the maps that are ready, never waiting for a network
// in live runs, and seeing exactly the maps a real-time system would have had in offline runs.
//
// Modes (DepthWorkerOptions::mode):
//   kOffline (default) — latency simulated in DATASET time, so a run gives the same maps for the
//     same frames however fast or loaded the machine is. The worker is one server that is busy
//     for `latency` (options, else provider->latency_s()) per request, in dataset time:
//       Submit(image, t_k): if the server is free at t_k the request starts at t_k and its map is
//         usable from t_k + latency; otherwise it waits in the pending queue (capacity
//         `queue_capacity`, default 1; when full, the OLDEST pending request is dropped and
//         counted) and starts the moment the server frees, first in first out — with the default
//         capacity 1 that is always the newest frame (latest wins).
//       TakeReady(t): every not-yet-returned result whose usable time is <= t, in frame order.
//     Dataset time advances only through Submit(t) and TakeReady(t) (non-decreasing; stamps
//     passed to Submit strictly increasing). The provider runs on the worker thread, in start
//     order, as soon as a request has started in dataset time. TakeReady WAITS for the thread to
//     finish computing exactly the results it returns: that wait is compute catch-up on a slow
//     machine, never the simulated latency, and it is what makes the run deterministic.
//   kLive — wall clock: Submit queues (same bounded, drop-oldest queue) and returns at once; the
//     thread takes the queued requests in order as it becomes free; TakeReady returns whatever
//     has finished by now and never blocks. `t` is ignored.
//   kSynchronous — Submit runs the provider inline and TakeReady returns its result; for
//     providers fast enough to call on the estimator's thread (files, zero latency). No thread.
//
// Results: DepthPrediction with t_ns = the submitted frame's stamp (set by the worker, whatever
// the provider wrote) and compute_ms = the wall time of Predict. A provider exception is caught
// on the worker thread: the result carries an empty map and the exception text in `error`, is
// counted as failed, and the worker goes on. A provider's empty map (a documented skip) is passed
// on with its error (or "empty map" when the provider gave none) and counted.
//
// Example (offline run at the camera rate):
//   DepthWorker worker(std::make_unique<SimulatedDepthProvider>(...), DepthWorkerOptions{});
//   for each frame k:  worker.Submit(image_k, t_k);
//                      for (DepthPrediction& p : worker.TakeReady(t_k)) use(p);  // p.t_ns <= t_k
//
// Thread safety: Submit, TakeReady and Stop from ONE producer thread; stats() from any thread.
// Stop() (and the destructor) signals the thread and joins it: the Predict call running at that
// moment is allowed to finish (a provider cannot be interrupted), every other queued request and
// every untaken result is discarded. After Stop, Submit throws std::logic_error and TakeReady
// returns nothing.
//
// Pitfalls: in offline mode the computed-but-not-yet-usable results are held until taken, so
// call TakeReady regularly (once per frame); its wait is bounded by the compute time of the
// requests started before t.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "mdevio/depth/depth_provider.h"

namespace mdevio::depth {

enum class DepthWorkerMode { kOffline, kLive, kSynchronous };

struct DepthWorkerOptions {
  DepthWorkerMode mode = DepthWorkerMode::kOffline;
  // Requests that may wait while the provider is busy (not counting the one being served).
  int queue_capacity = 1;
  // Simulated latency in seconds for kOffline; < 0 means provider->latency_s(). Ignored by the
  // other modes (their latency is the real one).
  double latency_s = -1.0;

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

struct DepthWorkerStats {
  int64_t submitted = 0;   // Submit calls accepted
  int64_t started = 0;     // requests handed to the provider (offline: started in dataset time)
  int64_t completed = 0;   // Predict calls that returned or threw
  int64_t dropped = 0;     // pending requests pushed out of the full queue (latest wins)
  int64_t failed = 0;      // Predict threw (map empty, error set)
  int64_t empty_maps = 0;  // Predict returned an empty map (documented skip)
  int64_t delivered = 0;         // results returned by TakeReady
  int64_t delivered_usable = 0;  // ... of which with a non-empty map
  double compute_ms_mean = 0;    // wall time of Predict over completed requests
  double compute_ms_p95 = 0;
  double simulated_latency_s = 0;  // kOffline: the latency applied; 0 otherwise

  // Share of `frames` (the caller's frame count) that received a usable map: delivered_usable /
  // frames; 0 when frames <= 0.
  double UsableMapShare(int64_t frames) const;
};

class DepthWorker {
 public:
  // Takes ownership of the provider (non-null, else std::invalid_argument); validates options;
  // starts the thread in kOffline and kLive.
  DepthWorker(std::unique_ptr<DepthProvider> provider, const DepthWorkerOptions& options);
  ~DepthWorker();  // Stop()
  DepthWorker(const DepthWorker&) = delete;
  DepthWorker& operator=(const DepthWorker&) = delete;

  // image: CV_8UC1 or CV_8UC3 (copied: the caller may reuse its buffer). t_ns: the frame's stamp,
  // strictly increasing over calls and (offline) not before the last TakeReady time; else
  // std::invalid_argument. Throws std::logic_error after Stop().
  void Submit(const cv::Mat& image, int64_t t_ns);

  // The results usable at t_ns (kOffline; see above) or finished by now (kLive, kSynchronous), in
  // frame order, each returned once.
  std::vector<DepthPrediction> TakeReady(int64_t t_ns);

  // Signals the thread, waits for it to end, discards what is queued. Idempotent.
  void Stop();

  DepthWorkerStats stats() const;
  const DepthWorkerOptions& options() const { return options_; }
  // The latency kOffline simulates, in ns (options override or provider->latency_s()).
  int64_t latency_ns() const { return latency_ns_; }
  const DepthProvider& provider() const { return *provider_; }

 private:
  struct Shared;  // everything the two threads touch, behind one mutex (depth_worker.cpp)
  struct Schedule;  // kOffline dataset-time state, producer thread only

  void Run();
  DepthPrediction Compute(const cv::Mat& image, int64_t t_ns);
  void AdvanceOffline(int64_t t_ns);

  DepthWorkerOptions options_;
  std::unique_ptr<DepthProvider> provider_;
  int64_t latency_ns_ = 0;
  std::unique_ptr<Shared> shared_;
  std::unique_ptr<Schedule> schedule_;
  bool stopped_ = false;  // producer thread only
  int64_t last_submit_t_ns_ = std::numeric_limits<int64_t>::min();  // producer thread only
};

}  // namespace mdevio::depth
