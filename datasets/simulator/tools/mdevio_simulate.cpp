// mdevio_simulate: generates one named simulated sequence (or lists the suite) in EuRoC format.
//   mdevio_simulate --list
//   mdevio_simulate --sequence rich_handheld --out /tmp/sim/rich_handheld
//   mdevio_simulate --sequence ground_street --preview /tmp/previews --preview-frames 3 --no-output
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "mdevio/simulator/sequence_output.h"
#include "mdevio/simulator/simulated_sequence.h"
#include "mdevio/simulator/suite.h"

int main(int argc, char** argv) {
  CLI::App app{"MDE-VIO simulator: renders a named sequence of the suite into EuRoC format"};
  std::string name, out, preview, shared = MDEVIO_DEFAULT_SHARED_DATA;
  double duration = 0;
  uint64_t seed = 1;
  int threads = 1, preview_frames = 4;
  bool list = false, no_output = false, no_networks = false, no_depth = false, overwrite = false;
  app.add_flag("--list", list, "list the suite and exit");
  app.add_option("--sequence,-s", name, "name of a suite sequence (see --list)");
  app.add_option("--out,-o", out, "output folder (will hold mav0/)");
  app.add_option("--duration", duration, "override the preset duration [s]");
  app.add_option("--seed", seed, "seed (same seed, same sequence)");
  app.add_option("--threads", threads, "render threads (output does not depend on it)")->check(CLI::Range(1, 16));
  app.add_option("--shared-data", shared, "folder with trajectories/euroc/ (for euroc_mav)");
  app.add_option("--preview", preview, "also write a few frames as PNG (image and depth) to this folder");
  app.add_option("--preview-frames", preview_frames, "number of preview frames, evenly spaced");
  app.add_flag("--no-output", no_output, "do not write the EuRoC folder");
  app.add_flag("--no-networks", no_networks, "skip the simulated depth networks");
  app.add_flag("--no-depth", no_depth, "skip ground-truth depth maps");
  app.add_flag("--overwrite", overwrite, "write into an existing mav0/");
  CLI11_PARSE(app, argc, argv);

  try {
    if (list) {
      for (const auto& e : mdevio::sim::SuiteEntries()) {
        std::printf("%-18s %6.0f s  %s\n", e.name.c_str(), e.duration_s, e.stresses.c_str());
      }
      return 0;
    }
    if (name.empty()) throw std::invalid_argument("--sequence is required (or --list)");
    if (out.empty() && !no_output) throw std::invalid_argument("--out is required unless --no-output");
    mdevio::sim::SuiteOptions so;
    so.seed = seed;
    so.duration_s = duration;
    so.shared_data_dir = shared;
    so.render_threads = threads;
    mdevio::sim::SimulatedSequence seq(mdevio::sim::MakeSuiteScenario(name, so));
    std::printf("%s: %zu frames at %.0f Hz, %zu IMU samples, %.1f s\n", name.c_str(), seq.num_frames(),
                seq.scenario().camera_rate_hz, seq.imu_samples().size(), seq.scenario().trajectory->duration_s());
    {
      // Motion summary (for the suite table in docs/simulator.md).
      double length = 0, w_sum = 0, w_max = 0, a_max = 0, v_max = 0;
      const auto& imu = seq.imu_samples();
      for (size_t k = 0; k < imu.size(); ++k) {
        const auto& t = imu[k].truth;
        if (k > 0) length += (t.p_w_b - imu[k - 1].truth.p_w_b).norm();
        w_sum += t.w_b.norm();
        w_max = std::max(w_max, t.w_b.norm());
        a_max = std::max(a_max, t.a_w.norm());
        v_max = std::max(v_max, t.v_w.norm());
      }
      std::printf("motion: length %.1f m, max speed %.2f m/s, max |a| %.2f m/s^2, mean |w| %.2f rad/s, max |w| %.2f rad/s\n",
                  length, v_max, a_max, w_sum / std::max<size_t>(1, imu.size()), w_max);
    }
    if (!preview.empty()) {
      std::filesystem::create_directories(preview);
      for (int i = 0; i < preview_frames; ++i) {
        const size_t k = seq.num_frames() * static_cast<size_t>(i) / static_cast<size_t>(std::max(1, preview_frames));
        const mdevio::sim::SimFrame f = seq.RenderFrame(k);
        const std::string base = preview + "/" + name + "_" + std::to_string(k);
        cv::imwrite(base + ".png", f.image);
        cv::Mat d8;
        cv::Mat inv = 1.0 / (f.depth_m + 1e-3);
        inv.convertTo(d8, CV_8U, 255.0);  // 1 m -> 255, farther darker
        cv::imwrite(base + "_depth.png", d8);
      }
      std::printf("previews written to %s\n", preview.c_str());
    }
    if (no_output) return 0;
    mdevio::sim::OutputOptions oo;
    oo.write_depth = !no_depth;
    oo.write_networks = !no_networks;
    oo.overwrite = overwrite;
    oo.progress = [](size_t k, size_t n) {
      if (k % 50 == 0 || k == n) {
        std::fprintf(stderr, "\r  frame %zu / %zu", k, n);
        if (k == n) std::fprintf(stderr, "\n");
      }
    };
    const mdevio::sim::OutputStats st = mdevio::sim::WriteSimulatedEuroc(seq, out, oo);
    std::printf("wrote %s: %zu frames, %zu IMU samples in %.1f s (render %.1f ms/frame, networks %.1f ms/frame)\n",
                out.c_str(), st.frames, st.imu_samples, st.seconds_total,
                st.frames ? 1e3 * st.seconds_render / st.frames : 0.0,
                st.frames ? 1e3 * st.seconds_networks / st.frames : 0.0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mdevio_simulate: %s\n", e.what());
    return 1;
  }
  return 0;
}
