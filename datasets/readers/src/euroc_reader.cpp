#include "mdevio/datasets/euroc_reader.h"

#include <filesystem>

#include "mdevio/datasets/dataset_error.h"
#include "mdevio/datasets/euroc_sensor_yaml.h"
#include "mdevio/datasets/image_io.h"
#include "mdevio/datasets/text_table.h"

namespace fs = std::filesystem;

namespace mdevio::datasets {
namespace {

const std::vector<std::string> kCameraColumns = {"timestamp [ns]", "filename"};
const std::vector<std::string> kImuColumns = {
    "timestamp [ns]",      "w_RS_S_x [rad s^-1]", "w_RS_S_y [rad s^-1]", "w_RS_S_z [rad s^-1]",
    "a_RS_S_x [m s^-2]",   "a_RS_S_y [m s^-2]",   "a_RS_S_z [m s^-2]"};
const std::vector<std::string> kGroundTruthColumns = {
    "timestamp",          "p_RS_R_x [m]",        "p_RS_R_y [m]",        "p_RS_R_z [m]",
    "q_RS_w []",          "q_RS_x []",           "q_RS_y []",           "q_RS_z []",
    "v_RS_R_x [m s^-1]",  "v_RS_R_y [m s^-1]",   "v_RS_R_z [m s^-1]",   "b_w_RS_S_x [rad s^-1]",
    "b_w_RS_S_y [rad s^-1]", "b_w_RS_S_z [rad s^-1]", "b_a_RS_S_x [m s^-2]",
    "b_a_RS_S_y [m s^-2]", "b_a_RS_S_z [m s^-2]"};

void RequireFile(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) throw DatasetError(p.string(), 0, "", "file does not exist");
}

void ReadFrames(const fs::path& cam_dir, const EurocReaderOptions& options, Sequence* seq) {
  const TextTable table = ReadTextTable((cam_dir / "data.csv").string(), Separator::kComma);
  if (table.rows.empty()) throw DatasetError(table.path, 0, "", "no frames");
  bool has_prev = false;
  int64_t prev = 0;
  for (const TextRow& row : table.rows) {
    const RowParser p(table, row, kCameraColumns);
    FrameRecord f;
    f.t_ns = p.Int64(0);
    CheckIncreasing(prev, f.t_ns, has_prev, table.path, row.line, kCameraColumns[0]);
    const fs::path image = cam_dir / "data" / p.Text(1);
    if (options.check_image_files_exist) {
      std::error_code ec;
      if (!fs::is_regular_file(image, ec))
        throw DatasetError(table.path, row.line, kCameraColumns[1],
                           "image file " + image.string() + " does not exist");
    }
    f.image_path = image.string();
    seq->frames.push_back(f);
    prev = f.t_ns;
    has_prev = true;
  }
}

void ReadImu(const fs::path& imu_dir, Sequence* seq) {
  const TextTable table = ReadTextTable((imu_dir / "data.csv").string(), Separator::kComma);
  if (table.rows.empty()) throw DatasetError(table.path, 0, "", "no IMU samples");
  seq->imu_records.reserve(table.rows.size());
  bool has_prev = false;
  int64_t prev = 0;
  for (const TextRow& row : table.rows) {
    const RowParser p(table, row, kImuColumns);
    ImuRecord r;
    r.t_ns = p.Int64(0);
    CheckIncreasing(prev, r.t_ns, has_prev, table.path, row.line, kImuColumns[0]);
    r.gyr = Eigen::Vector3d(p.Double(1), p.Double(2), p.Double(3));
    r.acc = Eigen::Vector3d(p.Double(4), p.Double(5), p.Double(6));
    seq->imu_records.push_back(r);
    prev = r.t_ns;
    has_prev = true;
  }
}

void ReadGroundTruth(const fs::path& csv, Sequence* seq) {
  const TextTable table = ReadTextTable(csv.string(), Separator::kComma);
  seq->ground_truth.reserve(table.rows.size());
  bool has_prev = false;
  int64_t prev = 0;
  for (const TextRow& row : table.rows) {
    const RowParser p(table, row, kGroundTruthColumns);
    GroundTruthRecord g;
    g.t_ns = p.Int64(0);
    CheckIncreasing(prev, g.t_ns, has_prev, table.path, row.line, kGroundTruthColumns[0]);
    g.p_w_b = Eigen::Vector3d(p.Double(1), p.Double(2), p.Double(3));
    Eigen::Quaterniond q(p.Double(4), p.Double(5), p.Double(6), p.Double(7));  // w x y z
    // A far-from-unit quaternion is a corrupt row, not rounding; rounding is normalized away.
    if (std::abs(q.norm() - 1.0) > 1e-3)
      throw DatasetError(table.path, row.line, kGroundTruthColumns[4],
                         "quaternion norm " + std::to_string(q.norm()) + " is not 1");
    g.q_w_b = q.normalized();
    g.v_w = Eigen::Vector3d(p.Double(8), p.Double(9), p.Double(10));
    g.bg = Eigen::Vector3d(p.Double(11), p.Double(12), p.Double(13));
    g.ba = Eigen::Vector3d(p.Double(14), p.Double(15), p.Double(16));
    seq->ground_truth.push_back(g);
    prev = g.t_ns;
    has_prev = true;
  }
}

}  // namespace

Sequence ReadEuroc(const std::string& root_in, const EurocReaderOptions& options) {
  std::error_code ec;
  const fs::path root = fs::absolute(fs::path(root_in), ec);
  if (!fs::is_directory(root, ec)) throw DatasetError(root_in, 0, "", "folder does not exist");
  fs::path mav0 = root / "mav0";
  if (!fs::is_directory(mav0, ec)) {
    if (fs::is_directory(root / options.camera_folder, ec)) {
      mav0 = root;  // given mav0/ itself
    } else {
      throw DatasetError(root.string(), 0, "", "no mav0/ folder: not a EuRoC ASL folder");
    }
  }
  const fs::path cam_dir = mav0 / options.camera_folder;
  const fs::path imu_dir = mav0 / options.imu_folder;
  RequireFile(cam_dir / "data.csv");
  RequireFile(cam_dir / "sensor.yaml");
  RequireFile(imu_dir / "data.csv");
  RequireFile(imu_dir / "sensor.yaml");

  Sequence seq;
  seq.root = mav0.parent_path().string();
  seq.name = (mav0 == root ? root.parent_path() : root).filename().string();
  seq.camera = ReadEurocCameraYaml((cam_dir / "sensor.yaml").string());
  seq.imu = ReadEurocImuYaml((imu_dir / "sensor.yaml").string());
  ReadFrames(cam_dir, options, &seq);
  ReadImu(imu_dir, &seq);

  const fs::path gt = mav0 / options.ground_truth_folder / "data.csv";
  if (fs::is_regular_file(gt, ec)) {
    ReadGroundTruth(gt, &seq);
  } else if (options.require_ground_truth) {
    throw DatasetError(gt.string(), 0, "", "ground truth required but file does not exist");
  }

  // The first image always, so that a wrong resolution fails here and not deep in a tracker.
  const std::size_t n = options.check_all_image_sizes ? seq.frames.size() : 1;
  for (std::size_t i = 0; i < n; ++i)
    LoadImage(seq.frames[i].image_path, seq.camera.width, seq.camera.height,
              ImageColor::kUnchanged);
  return seq;
}

}  // namespace mdevio::datasets
