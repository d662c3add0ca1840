// frontend_suite_stats: the KLT tracker on every sequence of the simulator suite, against ground
// truth (examples/frontend_suite/tracking_stats.h), printed as the markdown table of
// docs/frontend.md. Progress goes to stderr, the table to stdout.
//   frontend_suite_stats                       # first 10 s of every sequence, seed 1
//   frontend_suite_stats --only fast_stairwell dim_fast_blur --seconds 5
// Variants: the baseline tracker (default options); the same without the absolute corner floor
// (VINS-Mono's detection); Inverse DIFT fed the stable network's latest map that respects its
// latency; LK started from the ground-truth rotation between frames (standing in for the gyro).
// --sweep adds a grid over corner_min_eigenvalue and detect_on_equalized.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "frontend_suite/tracking_stats.h"

namespace {

using mdevio::examples::DepthUse;
using mdevio::examples::TrackingStats;
using mdevio::examples::VariantSpec;

// Three significant digits, as the table in docs/frontend.md; "n/a" when nothing was checked.
std::string Sig3(double x) {
  if (!std::isfinite(x)) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof(buf), std::fabs(x) >= 1000.0 ? "%.0f" : "%.3g", x);
  return buf;
}

std::string Fixed1(double x) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.1f", x);
  return buf;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"KLT tracking statistics against ground truth on the simulator suite (markdown table on stdout)"};
  std::vector<std::string> only;
  double seconds = 10.0;
  std::uint64_t seed = 1;
  int threads = 1;
  std::string shared = MDEVIO_DEFAULT_SHARED_DATA;
  app.add_option("--only", only, "run only these sequences (default: the whole suite)");
  app.add_option("--seconds", seconds, "first seconds of each sequence (at most its preset duration)")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "simulator seed (same seed, same sequence)");
  app.add_option("--threads", threads, "render threads (the statistics do not depend on it)")->check(CLI::Range(1, 16));
  bool sweep = false;
  app.add_flag("--sweep", sweep,
               "add variants over the absolute corner floor and the detection image (tuning of "
               "corner_min_eigenvalue / detect_on_equalized)");
  app.add_option("--shared-data", shared, "folder with trajectories/euroc/ (for euroc_mav; skipped when absent)");
  CLI11_PARSE(app, argc, argv);

  const std::vector<mdevio::sim::SuiteEntry>& suite = mdevio::sim::SuiteEntries();
  std::vector<mdevio::sim::SuiteEntry> selected;
  if (only.empty()) {
    selected = suite;
  } else {
    for (const std::string& name : only) {
      const auto it = std::find_if(suite.begin(), suite.end(), [&](const auto& e) { return e.name == name; });
      if (it == suite.end()) {
        std::string known;
        for (const auto& e : suite) known += " " + e.name;
        std::fprintf(stderr, "error: --only %s: not a suite sequence; known:%s\n", name.c_str(), known.c_str());
        return 2;
      }
      selected.push_back(*it);
    }
  }

  // "baseline" is the tracker's defaults; "no corner floor" is VINS-Mono's detection (relative
  // quality only), which the floor replaced as the default.
  const auto no_floor = [](mdevio::KltTrackerOptions* o) { o->corner_min_eigenvalue = 0.0; };
  std::vector<VariantSpec> specs = {
      {"baseline"},
      {"no corner floor (VINS-Mono)", DepthUse::kNone, mdevio::DiftVariant::kInverse, true, false, no_floor},
      {"Inverse DIFT", DepthUse::kDiftLatest, mdevio::DiftVariant::kInverse},
      {"rotation prediction (ground truth)", DepthUse::kNone, mdevio::DiftVariant::kInverse, true, true},
  };
  if (sweep) {
    for (const bool on_equalized : {true, false}) {
      for (const double floor : {0.0, 0.5, 1.0, 2.0, 4.0, 8.0}) {
        char label[96];
        std::snprintf(label, sizeof(label), "floor %.1f, detect on %s", floor, on_equalized ? "CLAHE" : "raw");
        specs.push_back({label, DepthUse::kNone, mdevio::DiftVariant::kInverse, true, false,
                         [=](mdevio::KltTrackerOptions* o) {
                           o->corner_min_eigenvalue = floor;
                           o->detect_on_equalized = on_equalized;
                         }});
      }
    }
  }

  std::vector<std::string> rows;
  std::vector<std::string> skipped;
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < selected.size(); ++i) {
    const mdevio::sim::SuiteEntry& entry = selected[i];
    mdevio::sim::SuiteOptions so;
    so.seed = seed;
    so.duration_s = std::min(seconds, entry.duration_s);
    so.shared_data_dir = shared;
    so.render_threads = threads;
    std::fprintf(stderr, "[%zu/%zu] %s: first %.1f s, seed %llu\n", i + 1, selected.size(), entry.name.c_str(),
                 so.duration_s, static_cast<unsigned long long>(seed));
    const auto t0 = std::chrono::steady_clock::now();
    mdevio::examples::SequenceResult result;
    try {
      result = mdevio::examples::RunSuiteSequence(entry.name, so, specs, [&](std::size_t done, std::size_t total) {
        if (done % 50 == 0 || done == total)
          std::fprintf(stderr, "  %s: %zu/%zu frames, %.0f s\n", entry.name.c_str(), done, total, Seconds(t0));
      });
    } catch (const std::runtime_error& e) {
      // Only euroc_mav reads a file (its real trajectory from ../shared/data): skip it when absent.
      if (entry.name != "euroc_mav") {
        std::fprintf(stderr, "error: %s: %s\n", entry.name.c_str(), e.what());
        return 1;
      }
      std::fprintf(stderr, "  skipping %s: %s (see --shared-data)\n", entry.name.c_str(), e.what());
      skipped.push_back(entry.name);
      continue;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s: %s\n", entry.name.c_str(), e.what());
      return 1;
    }
    if (!result.has_networks)
      std::fprintf(stderr, "  %s: simulator built without depth networks; DIFT tracked the plain image\n",
                   entry.name.c_str());
    for (std::size_t k = 0; k < result.stats.size(); ++k) {
      const TrackingStats& s = result.stats[k];
      std::fprintf(stderr, "  %-36s features/frame %.1f, checked %d\n", s.variant.c_str(), s.features_per_frame,
                   s.checked);
      std::string variant = s.variant;
      if (specs[k].depth != DepthUse::kNone && !result.has_networks) variant += " (no network)";
      rows.push_back("| " + (k == 0 ? s.sequence + " | " + std::to_string(s.frames) : std::string(" | ")) + " | " +
                     variant + " | " + Fixed1(s.features_per_frame) + " | " + Fixed1(s.mean_track_length) + " | " + Sig3(s.median_px) + " | " +
                     Sig3(s.p95_px) + " | " + Sig3(100.0 * s.outlier_fraction) + "% |");
    }
  }
  std::fprintf(stderr, "done in %.0f s\n", Seconds(start));

  std::printf("| sequence | frames | variant | features/frame | mean track length | median px | 95th px | outliers > 1 px |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const std::string& r : rows) std::printf("%s\n", r.c_str());
  for (const std::string& name : skipped) std::printf("\n%s skipped: no trajectory under --shared-data.\n", name.c_str());
  return 0;
}
