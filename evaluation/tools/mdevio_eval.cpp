// mdevio_eval: ATE and RPE of an estimated trajectory against ground truth.
//
//   mdevio_eval --gt gt.txt --est est.txt [--align sim3|se3|posyaw|none] [--rpe-delta 10]
//               [--gt-format tum|euroc|kitti] [--est-format tum|euroc|kitti] [--json out.json]
//
// Prints a short table; exits 1 with a message naming file and line on bad input. RPE is
// computed on the aligned estimate: for se3/posyaw this equals the unaligned RPE, for sim3 it is
// the RPE after scale correction.
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

#include "mdevio/evaluation/alignment.h"
#include "mdevio/evaluation/association.h"
#include "mdevio/evaluation/ate.h"
#include "mdevio/evaluation/rpe.h"
#include "mdevio/evaluation/trajectory_io.h"

namespace {

using namespace mdevio::evaluation;

struct ToolOptions {
  std::string gt_path;
  std::string est_path;
  std::string gt_format = "tum";
  std::string est_format = "tum";
  std::string align = "sim3";
  int align_num_poses = -1;
  double rpe_delta_m = 10.0;
  std::string rpe_pairs = "gt";
  AssociationOptions association;
  bool max_gap_given = false;
  std::string json_path;
  std::string aligned_out_path;
  std::string gt_out_path;
};

std::string JsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

std::string JsonString(const std::string& v) {
  std::string out = "\"";
  for (char c : v) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::string JsonStats(const ErrorStatistics& s) {
  std::ostringstream o;
  o << "{\"count\": " << s.count << ", \"rmse\": " << JsonNumber(s.rmse)
    << ", \"mean\": " << JsonNumber(s.mean) << ", \"median\": " << JsonNumber(s.median)
    << ", \"std\": " << JsonNumber(s.std) << ", \"min\": " << JsonNumber(s.min)
    << ", \"max\": " << JsonNumber(s.max) << ", \"sse\": " << JsonNumber(s.sse) << "}";
  return o.str();
}

void PrintRow(const char* name, const ErrorStatistics& s, const char* unit) {
  std::printf("%-22s %10.4f %10.4f %10.4f %10.4f %10.4f  %s\n", name, s.rmse, s.mean, s.median,
              s.max, s.std, unit);
}

int Run(const ToolOptions& opt) {
  const Trajectory gt = ReadTrajectory(opt.gt_path, ParseTrajectoryFormat(opt.gt_format));
  const Trajectory est = ReadTrajectory(opt.est_path, ParseTrajectoryFormat(opt.est_format));

  AssociationOptions assoc_options = opt.association;
  // KITTI stamps are pose indices (1 s apart): a 0.5 s gap limit would cover nothing.
  if (!opt.max_gap_given && opt.gt_format == "kitti") assoc_options.max_gap_s = 1.5;
  const Association assoc = Associate(gt, est, assoc_options);
  if (assoc.gt_est_indices.empty()) {
    std::ostringstream msg;
    msg << std::fixed << std::setprecision(3) << "no estimate pose of " << opt.est_path
        << " is within " << assoc_options.max_time_diff_s << " s of a pose of " << opt.gt_path
        << " (ground truth " << gt.t_s.front() << ".." << gt.t_s.back() << " s, estimate "
        << est.t_s.front() << ".." << est.t_s.back()
        << " s; check the time unit or use --t-offset / --t-max-diff)";
    throw std::runtime_error(msg.str());
  }
  const AssociatedTrajectories m = SelectAssociated(gt, est, assoc);

  AlignmentOptions align;
  align.type = ParseAlignmentType(opt.align);
  align.num_poses = opt.align_num_poses;
  const AteResult ate = ComputeAte(m.gt, m.est, align);
  const Trajectory est_aligned = Transformed(m.est, ate.alignment);

  RpeOptions rpe_options;
  rpe_options.delta_m = opt.rpe_delta_m;
  rpe_options.pairs_from_gt = opt.rpe_pairs == "gt";
  const RpeResult rpe = ComputeRpe(m.gt, est_aligned, rpe_options);

  std::printf("ground truth  %s: %zu poses, %.3f s\n", opt.gt_path.c_str(), gt.size(),
              gt.DurationS());
  std::printf("estimate      %s: %zu poses\n", opt.est_path.c_str(), est.size());
  std::printf("associated    %zu poses (max dt %.4f s), coverage %.1f %% of gt duration\n",
              assoc.gt_est_indices.size(), assoc_options.max_time_diff_s, 100.0 * assoc.coverage);
  std::printf("alignment     %s%s: scale %.6f\n", ToString(align.type).c_str(),
              align.num_poses > 0 ? (" (first " + std::to_string(align.num_poses) + " poses)").c_str()
                                  : "",
              ate.alignment.scale);
  std::printf("\n%-22s %10s %10s %10s %10s %10s\n", "", "rmse", "mean", "median", "max", "std");
  PrintRow("ATE translation", ate.translation_m, "m");
  PrintRow("ATE rotation", ate.rotation_deg, "deg");
  if (rpe.pairs.empty()) {
    std::printf("RPE (%.3g m): no pairs, the path is shorter than two steps\n", opt.rpe_delta_m);
  } else {
    const std::string t_name = "RPE translation " + JsonNumber(opt.rpe_delta_m) + "m";
    const std::string r_name = "RPE rotation " + JsonNumber(opt.rpe_delta_m) + "m";
    PrintRow(t_name.c_str(), rpe.translation_m, "m");
    PrintRow(r_name.c_str(), rpe.rotation_deg, "deg");
    std::printf("RPE pairs     %zu (path of the %s)\n", rpe.pairs.size(),
                rpe_options.pairs_from_gt ? "ground truth" : "estimate");
  }

  if (!opt.aligned_out_path.empty()) WriteTum(opt.aligned_out_path, est_aligned);
  if (!opt.gt_out_path.empty()) WriteTum(opt.gt_out_path, m.gt);

  if (!opt.json_path.empty()) {
    std::ofstream out(opt.json_path);
    if (!out) throw std::runtime_error(opt.json_path + ": cannot open file for writing");
    const Eigen::Matrix3d& R = ate.alignment.R;
    const Eigen::Vector3d& t = ate.alignment.t;
    out << "{\n  \"gt\": " << JsonString(opt.gt_path) << ",\n  \"est\": " << JsonString(opt.est_path)
        << ",\n  \"associated_poses\": " << assoc.gt_est_indices.size()
        << ",\n  \"coverage\": " << JsonNumber(assoc.coverage)
        << ",\n  \"alignment\": {\"type\": " << JsonString(ToString(align.type))
        << ", \"num_poses\": " << align.num_poses << ", \"scale\": "
        << JsonNumber(ate.alignment.scale) << ", \"R\": [";
    for (int k = 0; k < 9; ++k) out << (k ? ", " : "") << JsonNumber(R(k / 3, k % 3));
    out << "], \"t\": [" << JsonNumber(t.x()) << ", " << JsonNumber(t.y()) << ", "
        << JsonNumber(t.z()) << "]},\n  \"ate_translation_m\": " << JsonStats(ate.translation_m)
        << ",\n  \"ate_rotation_deg\": " << JsonStats(ate.rotation_deg)
        << ",\n  \"rpe\": {\"delta_m\": " << JsonNumber(opt.rpe_delta_m) << ", \"pairs_from\": "
        << JsonString(opt.rpe_pairs) << ", \"pairs\": " << rpe.pairs.size()
        << ", \"translation_m\": " << JsonStats(rpe.translation_m)
        << ", \"rotation_deg\": " << JsonStats(rpe.rotation_deg) << "}\n}\n";
    out.flush();
    if (!out) throw std::runtime_error(opt.json_path + ": write failed");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ToolOptions opt;
  CLI::App app{"ATE and RPE of an estimated trajectory against ground truth"};
  app.add_option("--gt", opt.gt_path, "ground-truth trajectory file")->required();
  app.add_option("--est", opt.est_path, "estimated trajectory file")->required();
  const std::vector<std::string> formats = {"tum", "euroc", "kitti"};
  app.add_option("--gt-format", opt.gt_format, "tum | euroc (state_groundtruth csv) | kitti")
      ->check(CLI::IsMember(formats))
      ->capture_default_str();
  app.add_option("--est-format", opt.est_format, "tum | euroc | kitti")
      ->check(CLI::IsMember(formats))
      ->capture_default_str();
  app.add_option("--align", opt.align, "sim3 (paper) | se3 | posyaw | none")
      ->check(CLI::IsMember({"sim3", "se3", "posyaw", "none"}))
      ->capture_default_str();
  app.add_option("--n-align", opt.align_num_poses, "align on the first N associated poses only")
      ->check(CLI::PositiveNumber);
  app.add_option("--rpe-delta", opt.rpe_delta_m, "RPE step along the path [m]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--rpe-pairs", opt.rpe_pairs, "path that defines RPE pairs: gt | est (evo default)")
      ->check(CLI::IsMember({"gt", "est"}))
      ->capture_default_str();
  app.add_option("--t-max-diff", opt.association.max_time_diff_s,
                 "max timestamp difference for association [s]")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--t-offset", opt.association.est_time_offset_s,
                 "added to estimate timestamps before association [s]")
      ->capture_default_str();
  app.add_option("--max-gap", opt.association.max_gap_s,
                 "gaps between associated poses longer than this are not covered [s] "
                 "(default 0.5, 1.5 for kitti)")
      ->check(CLI::PositiveNumber)
      ->each([&opt](const std::string&) { opt.max_gap_given = true; });
  app.add_option("--json", opt.json_path, "write all results as JSON");
  app.add_option("--save-aligned", opt.aligned_out_path,
                 "write the associated, aligned estimate (TUM)");
  app.add_option("--save-gt", opt.gt_out_path, "write the associated ground truth (TUM)");
  CLI11_PARSE(app, argc, argv);

  try {
    return Run(opt);
  } catch (const std::exception& e) {
    std::cerr << "mdevio_eval: error: " << e.what() << "\n";
    return 1;
  }
}
