// DepthWorker: results belong to their frames, offline runs follow the dataset-time schedule
// exactly whatever the provider's wall time, live Submit never waits for the provider, shutdown
// with work in flight neither hangs nor leaks, provider exceptions become failed results.
// No wall-clock thresholds: timing enters only as random or fixed sleeps that must NOT change
// what is asserted.
#include "mdevio/depth/depth_worker.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace mdevio::depth {
namespace {

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kT0 = 1'000'000'000;  // first frame at 1 s: stamps are not small numbers

// Live fake providers, so that a test can see the worker destroyed the one it owned.
std::atomic<int> g_live_providers{0};

// Counts live cv::Mat buffers (every allocation through OpenCV's default allocator while
// installed), so that a test can see the worker's image copies and results were all freed.
class CountingAllocator : public cv::MatAllocator {
 public:
  cv::UMatData* allocate(int dims, const int* sizes, int type, void* data, size_t* step,
                         cv::AccessFlag flags, cv::UMatUsageFlags usage) const override {
    cv::UMatData* u = std_->allocate(dims, sizes, type, data, step, flags, usage);
    if (u) {
      u->currAllocator = this;  // so the release comes back here
      ++live_;
    }
    return u;
  }
  bool allocate(cv::UMatData* u, cv::AccessFlag flags, cv::UMatUsageFlags usage) const override {
    return std_->allocate(u, flags, usage);
  }
  void deallocate(cv::UMatData* u) const override {
    if (!u) return;
    --live_;
    u->currAllocator = std_;
    std_->deallocate(u);
  }
  int live() const { return live_.load(); }

 private:
  cv::MatAllocator* std_ = cv::Mat::getStdAllocator();
  mutable std::atomic<int> live_{0};
};

// Installs a CountingAllocator for the scope of a test.
class ScopedCountingAllocator {
 public:
  ScopedCountingAllocator() : previous_(cv::Mat::getDefaultAllocator()) {
    cv::Mat::setDefaultAllocator(&allocator_);
  }
  ~ScopedCountingAllocator() { cv::Mat::setDefaultAllocator(previous_); }
  int live() const { return allocator_.live(); }

 private:
  CountingAllocator allocator_;
  cv::MatAllocator* previous_;
};

// Encodes the frame in the map: (0,0) = t in ms since kT0, (0,1) = how many Predict calls came
// before (so the compute order is visible), (0,2) = the image's first pixel.
cv::Mat StampMap(int64_t t_ns, int call, const cv::Mat& image) {
  cv::Mat m(4, 6, CV_32F, cv::Scalar(1.0f));
  m.at<float>(0, 0) = static_cast<float>((t_ns - kT0) / kMs);
  m.at<float>(0, 1) = static_cast<float>(call);
  m.at<float>(0, 2) = static_cast<float>(image.at<uchar>(0, 0));
  return m;
}

// Answers with StampMap after sleeping a random wall time (seeded from the machine, so two runs
// differ in timing), or a fixed one.
class SleepyProvider : public DepthProvider {
 public:
  SleepyProvider(double latency_s, int max_sleep_ms, bool random_sleep)
      : latency_s_(latency_s), max_sleep_ms_(max_sleep_ms), random_(random_sleep),
        rng_(std::random_device{}()) {
    ++g_live_providers;
  }
  ~SleepyProvider() override { --g_live_providers; }
  DepthPrediction Predict(const cv::Mat& image, int64_t t_ns) override {
    const int ms = random_ ? std::uniform_int_distribution<int>(0, max_sleep_ms_)(rng_)
                           : max_sleep_ms_;
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    DepthPrediction p;
    p.map = StampMap(t_ns, calls_++, image);
    p.kind = DepthKind::kInverse;
    return p;
  }
  std::string name() const override { return "fake:sleepy"; }
  double latency_s() const override { return latency_s_; }

 private:
  double latency_s_;
  int max_sleep_ms_;
  bool random_;
  std::mt19937 rng_;
  int calls_ = 0;
};

// A gate the test opens from outside; counts how many Predict calls entered and finished.
struct Latch {
  std::mutex mu;
  std::condition_variable cv;
  bool open = false;
  int entered = 0;
  int finished = 0;

  void Open() {
    { std::lock_guard<std::mutex> l(mu); open = true; }
    cv.notify_all();
  }
  void WaitEntered(int n) {
    std::unique_lock<std::mutex> l(mu);
    cv.wait(l, [&] { return entered >= n; });
  }
  int Finished() {
    std::lock_guard<std::mutex> l(mu);
    return finished;
  }
};

class LatchProvider : public DepthProvider {
 public:
  explicit LatchProvider(std::shared_ptr<Latch> latch) : latch_(std::move(latch)) {
    ++g_live_providers;
  }
  ~LatchProvider() override { --g_live_providers; }
  DepthPrediction Predict(const cv::Mat& image, int64_t t_ns) override {
    std::unique_lock<std::mutex> l(latch_->mu);
    ++latch_->entered;
    latch_->cv.notify_all();
    latch_->cv.wait(l, [&] { return latch_->open; });
    ++latch_->finished;
    DepthPrediction p;
    p.map = StampMap(t_ns, calls_++, image);
    return p;
  }
  std::string name() const override { return "fake:latch"; }
  double latency_s() const override { return 0.2; }

 private:
  std::shared_ptr<Latch> latch_;
  int calls_ = 0;
};

// Throws on every third frame, returns an empty map (a documented skip) on every fifth.
class FlakyProvider : public DepthProvider {
 public:
  FlakyProvider() { ++g_live_providers; }
  ~FlakyProvider() override { --g_live_providers; }
  DepthPrediction Predict(const cv::Mat& image, int64_t t_ns) override {
    const int k = calls_++;
    if (k % 3 == 1) throw std::runtime_error("fake:flaky: boom at t_ns " + std::to_string(t_ns));
    DepthPrediction p;
    if (k % 5 == 4) {
      p.error = "fake:flaky: no map for this frame";
      return p;
    }
    p.map = StampMap(t_ns, k, image);
    return p;
  }
  std::string name() const override { return "fake:flaky"; }
  double latency_s() const override { return 0.0; }

 private:
  int calls_ = 0;
};

cv::Mat FrameImage(int k) { return cv::Mat(8, 12, CV_8UC1, cv::Scalar(k % 256)); }
int64_t FrameTime(int k, int64_t period_ns) { return kT0 + k * period_ns; }
// One offline run: 20 frames at 20 Hz, latency 120 ms. Returns, per TakeReady call, the frame
// indices returned (the last entry is the final TakeReady well after the last frame).
struct OfflineRun {
  std::vector<std::vector<int>> taken;
  DepthWorkerStats stats;
};

OfflineRun RunOffline(bool random_sleep, int max_sleep_ms) {
  DepthWorkerOptions o;
  o.mode = DepthWorkerMode::kOffline;
  DepthWorker worker(std::make_unique<SleepyProvider>(0.120, max_sleep_ms, random_sleep), o);
  EXPECT_EQ(worker.latency_ns(), 120 * kMs);
  OfflineRun run;
  cv::Mat buffer;  // reused like a camera driver's buffer: the worker must copy
  int64_t last_t = 0;
  int expected_call = 0;
  auto take = [&](int64_t t) {
    std::vector<int> frames;
    for (const DepthPrediction& p : worker.TakeReady(t)) {
      EXPECT_FALSE(p.map.empty()) << p.error;
      const int k = static_cast<int>((p.t_ns - kT0) / (50 * kMs));
      // The map was computed from this frame's image and stamp ...
      EXPECT_EQ(p.map.at<float>(0, 0), static_cast<float>((p.t_ns - kT0) / kMs));
      EXPECT_EQ(p.map.at<float>(0, 2), static_cast<float>(k));
      // ... in start order, one call per served frame, stamps increasing.
      EXPECT_EQ(p.map.at<float>(0, 1), static_cast<float>(expected_call++));
      EXPECT_GT(p.t_ns, last_t);
      EXPECT_LE(p.t_ns, t);
      last_t = p.t_ns;
      frames.push_back(k);
    }
    run.taken.push_back(frames);
  };
  for (int k = 0; k < 20; ++k) {
    FrameImage(k).copyTo(buffer);
    const int64_t t = FrameTime(k, 50 * kMs);
    worker.Submit(buffer, t);
    buffer.setTo(cv::Scalar(255));  // overwrite at once: a missing copy would show in (0,2)
    take(t);
  }
  take(FrameTime(40, 50 * kMs));
  run.stats = worker.stats();
  return run;
}

TEST(DepthWorker, OptionsValidateNameTheField) {
  DepthWorkerOptions o;
  o.queue_capacity = 0;
  try {
    o.Validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("queue_capacity"), std::string::npos) << e.what();
  }
  o = DepthWorkerOptions{};
  o.latency_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(o.Validate(), std::invalid_argument);
  EXPECT_THROW(DepthWorker(nullptr, DepthWorkerOptions{}), std::invalid_argument);
}

// Latency 120 ms, frames every 50 ms, one pending slot. By hand (times in ms after the first
// frame; "fK@s->u": frame K starts at s, usable at u):
//   f0@0->120; f1 pending, pushed out by f2; f2@120->240 (starts when the server frees, seen at
//   the Submit of f3); f3 out by f4; f4@240->360; f5, f6 out; f7@360->480; f8 out; f9@480->600;
//   f10 out; f11@600->720; f12, f13 out; f14@720->840; f15 out; f16@840->960; f17, f18 out;
//   f19 pending at the end, starts at 960 -> 1080.
// TakeReady(t_k) right after Submit(t_k) returns: k=3: f0, k=5: f2, k=8: f4, k=10: f7,
// k=12: f9 (usable exactly at 600), k=15: f11, k=17: f14, final: f16, f19. Served 9, dropped 11.
TEST(DepthWorker, OfflineFollowsTheDatasetTimeScheduleWhateverTheWallTime) {
  std::vector<std::vector<int>> expected(21);
  expected[3] = {0};
  expected[5] = {2};
  expected[8] = {4};
  expected[10] = {7};
  expected[12] = {9};
  expected[15] = {11};
  expected[17] = {14};
  expected[20] = {16, 19};

  // Two runs whose provider sleeps a random 0..40 ms (often longer than the 50 ms frame period
  // allows for compute catch-up, sometimes not at all), and one that answers at once.
  const OfflineRun a = RunOffline(true, 40);
  const OfflineRun b = RunOffline(true, 40);
  const OfflineRun c = RunOffline(false, 0);
  for (const OfflineRun* r : {&a, &b, &c}) {
    EXPECT_EQ(r->taken, expected);
    EXPECT_EQ(r->stats.submitted, 20);
    EXPECT_EQ(r->stats.started, 9);
    EXPECT_EQ(r->stats.completed, 9);
    EXPECT_EQ(r->stats.dropped, 11);
    EXPECT_EQ(r->stats.failed, 0);
    EXPECT_EQ(r->stats.delivered, 9);
    EXPECT_EQ(r->stats.delivered_usable, 9);
    EXPECT_DOUBLE_EQ(r->stats.UsableMapShare(20), 9.0 / 20.0);
    EXPECT_DOUBLE_EQ(r->stats.simulated_latency_s, 0.120);
    EXPECT_GE(r->stats.compute_ms_p95, 0.0);
  }
}

TEST(DepthWorker, OfflineZeroLatencyServesEveryFrameAtOnce) {
  DepthWorkerOptions o;
  o.latency_s = 0.0;  // overrides the provider's 0.3 s
  DepthWorker worker(std::make_unique<SleepyProvider>(0.3, 3, true), o);
  for (int k = 0; k < 10; ++k) {
    const int64_t t = FrameTime(k, 50 * kMs);
    worker.Submit(FrameImage(k), t);
    const std::vector<DepthPrediction> got = worker.TakeReady(t);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0].t_ns, t);
    EXPECT_EQ(got[0].map.at<float>(0, 1), static_cast<float>(k));
  }
  EXPECT_EQ(worker.stats().dropped, 0);
}

TEST(DepthWorker, OfflineLongerQueueKeepsTheNewestRequestsInOrder) {
  // Latency 120 ms, frames every 50 ms, two pending slots: f0@0->120; f1, f2 wait; f1 starts
  // at 120 (seen at f3's Submit, 150), so f1 is served and f3 then pushes out f2 at 200, ...
  // Beyond the first frames checked by properties: served frames strictly increase, every
  // submitted frame is served or dropped, and drops only ever hit the oldest pending frame, so
  // the last submitted frame is always served.
  DepthWorkerOptions o;
  o.queue_capacity = 2;
  DepthWorker worker(std::make_unique<SleepyProvider>(0.120, 5, true), o);
  std::vector<int64_t> served;
  for (int k = 0; k < 30; ++k) {
    const int64_t t = FrameTime(k, 50 * kMs);
    worker.Submit(FrameImage(k), t);
    for (const DepthPrediction& p : worker.TakeReady(t)) served.push_back(p.t_ns);
  }
  for (const DepthPrediction& p : worker.TakeReady(FrameTime(100, 50 * kMs)))
    served.push_back(p.t_ns);
  const DepthWorkerStats s = worker.stats();
  ASSERT_FALSE(served.empty());
  for (std::size_t i = 1; i < served.size(); ++i) EXPECT_GT(served[i], served[i - 1]);
  EXPECT_EQ(static_cast<int64_t>(served.size()) + s.dropped, 30);
  EXPECT_EQ(served.back(), FrameTime(29, 50 * kMs));
  EXPECT_EQ(served.front(), FrameTime(0, 50 * kMs));
  EXPECT_EQ(served[1], FrameTime(1, 50 * kMs));  // f1 waited in the queue and was not dropped
}

TEST(DepthWorker, LiveSubmitNeverWaitsForTheProvider) {
  auto latch = std::make_shared<Latch>();
  DepthWorkerOptions o;
  o.mode = DepthWorkerMode::kLive;
  DepthWorker worker(std::make_unique<LatchProvider>(latch), o);
  constexpr int kN = 6;
  worker.Submit(FrameImage(0), FrameTime(0, 50 * kMs));
  latch->WaitEntered(1);  // the provider now holds frame 0 and cannot finish until we open
  for (int k = 1; k < kN; ++k) {
    worker.Submit(FrameImage(k), FrameTime(k, 50 * kMs));
    EXPECT_TRUE(worker.TakeReady(0).empty());  // nothing finished, and it did not wait
  }
  // All kN Submit calls returned while the provider had finished none of them.
  EXPECT_EQ(latch->Finished(), 0);
  DepthWorkerStats s = worker.stats();
  EXPECT_EQ(s.submitted, kN);
  EXPECT_EQ(s.dropped, kN - 2);  // one in service, one pending (the newest)
  latch->Open();
  std::vector<DepthPrediction> got;
  while (got.size() < 2) {  // no bound: ctest's timeout catches a hang
    for (DepthPrediction& p : worker.TakeReady(0)) got.push_back(std::move(p));
    std::this_thread::yield();
  }
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].t_ns, FrameTime(0, 50 * kMs));
  EXPECT_EQ(got[1].t_ns, FrameTime(kN - 1, 50 * kMs));
  EXPECT_EQ(got[1].map.at<float>(0, 2), static_cast<float>(kN - 1));
  s = worker.stats();
  EXPECT_EQ(s.completed, 2);
  EXPECT_EQ(s.delivered_usable, 2);
}

TEST(DepthWorker, ShutdownWithRequestsInFlightNeitherHangsNorLeaks) {
  ScopedCountingAllocator counting;
  const int mats_before = counting.live();
  for (DepthWorkerMode mode : {DepthWorkerMode::kLive, DepthWorkerMode::kOffline}) {
    auto latch = std::make_shared<Latch>();
    {
      DepthWorkerOptions o;
      o.mode = mode;
      o.latency_s = 0.0;
      auto worker = std::make_unique<DepthWorker>(std::make_unique<LatchProvider>(latch), o);
      EXPECT_EQ(g_live_providers.load(), 1);
      worker->Submit(FrameImage(0), FrameTime(0, 50 * kMs));
      latch->WaitEntered(1);  // frame 0 is blocked inside Predict
      worker->Submit(FrameImage(1), FrameTime(1, 50 * kMs));  // queued behind it
      worker->Submit(FrameImage(2), FrameTime(2, 50 * kMs));
      EXPECT_GT(counting.live(), mats_before);  // the copies exist
      // Open the latch only after the destructor has had time to start waiting for the
      // thread; the sleep sets no bound on anything, it just makes the interesting order likely.
      std::thread opener([latch] {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        latch->Open();
      });
      worker.reset();  // must return once Predict does
      opener.join();
    }
    EXPECT_EQ(g_live_providers.load(), 0);
    EXPECT_EQ(latch->entered, 1) << "queued requests were discarded, not computed";
    EXPECT_EQ(counting.live(), mats_before) << "image copies or results leaked";
  }
}

TEST(DepthWorker, DestroyingWithASlowProviderAndUntakenResults) {
  ScopedCountingAllocator counting;
  const int mats_before = counting.live();
  {
    DepthWorkerOptions o;
    o.queue_capacity = 3;
    DepthWorker worker(std::make_unique<SleepyProvider>(0.01, 20, false), o);
    for (int k = 0; k < 8; ++k) worker.Submit(FrameImage(k), FrameTime(k, 50 * kMs));
    // Nothing taken: started requests, computed results and pending ones all die with it.
  }
  EXPECT_EQ(g_live_providers.load(), 0);
  EXPECT_EQ(counting.live(), mats_before);
}

TEST(DepthWorker, ProviderExceptionsBecomeFailedResults) {
  for (DepthWorkerMode mode : {DepthWorkerMode::kSynchronous, DepthWorkerMode::kOffline}) {
    DepthWorkerOptions o;
    o.mode = mode;
    DepthWorker worker(std::make_unique<FlakyProvider>(), o);  // latency 0
    int failed = 0, empty = 0, good = 0;
    for (int k = 0; k < 15; ++k) {
      const int64_t t = FrameTime(k, 50 * kMs);
      worker.Submit(FrameImage(k), t);
      const std::vector<DepthPrediction> got = worker.TakeReady(t);
      ASSERT_EQ(got.size(), 1u) << "frame " << k;
      const DepthPrediction& p = got[0];
      EXPECT_EQ(p.t_ns, t);
      if (k % 3 == 1) {
        ++failed;
        EXPECT_TRUE(p.map.empty());
        EXPECT_NE(p.error.find("boom at t_ns " + std::to_string(t)), std::string::npos)
            << p.error;
      } else if (k % 5 == 4) {
        ++empty;
        EXPECT_TRUE(p.map.empty());
        EXPECT_NE(p.error.find("no map for this frame"), std::string::npos) << p.error;
      } else {
        ++good;
        ASSERT_FALSE(p.map.empty());
        EXPECT_TRUE(p.error.empty());
        EXPECT_EQ(p.map.at<float>(0, 1), static_cast<float>(k));
      }
    }
    const DepthWorkerStats s = worker.stats();
    EXPECT_EQ(s.failed, failed);
    EXPECT_EQ(s.empty_maps, empty);
    EXPECT_EQ(s.completed, 15);
    EXPECT_EQ(s.delivered, 15);
    EXPECT_EQ(s.delivered_usable, good);
    EXPECT_DOUBLE_EQ(s.UsableMapShare(15), good / 15.0);
  }
}

TEST(DepthWorker, RejectsStampsOutOfOrderAndUseAfterStop) {
  DepthWorker worker(std::make_unique<FlakyProvider>(), DepthWorkerOptions{});
  worker.Submit(FrameImage(0), FrameTime(5, 50 * kMs));
  EXPECT_THROW(worker.Submit(FrameImage(0), FrameTime(5, 50 * kMs)), std::invalid_argument);
  EXPECT_THROW(worker.Submit(FrameImage(0), FrameTime(4, 50 * kMs)), std::invalid_argument);
  worker.TakeReady(FrameTime(8, 50 * kMs));
  EXPECT_THROW(worker.TakeReady(FrameTime(7, 50 * kMs)), std::invalid_argument);
  EXPECT_THROW(worker.Submit(FrameImage(0), FrameTime(7, 50 * kMs)), std::invalid_argument);
  EXPECT_THROW(worker.Submit(cv::Mat(), FrameTime(9, 50 * kMs)), std::invalid_argument);
  EXPECT_THROW(worker.Submit(cv::Mat(4, 4, CV_32F), FrameTime(9, 50 * kMs)),
               std::invalid_argument);
  worker.Stop();
  worker.Stop();
  EXPECT_THROW(worker.Submit(FrameImage(0), FrameTime(9, 50 * kMs)), std::logic_error);
  EXPECT_TRUE(worker.TakeReady(FrameTime(9, 50 * kMs)).empty());
}

}  // namespace
}  // namespace mdevio::depth
