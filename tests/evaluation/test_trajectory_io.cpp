// TUM / KITTI / EuRoC-csv readers and the TUM writer: values, round trip, and errors that name
// file, line and field.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>

#include "mdevio/evaluation/trajectory_io.h"

namespace mdevio {
namespace evaluation {
namespace {

std::string WriteFile(const std::string& name, const std::string& content) {
  const std::string path = ::testing::TempDir() + "/mdevio_eval_io_" + name;
  std::ofstream(path) << content;
  return path;
}

// Runs fn, expects FileFormatError, and returns its message.
template <typename Fn>
std::string ErrorOf(Fn fn) {
  try {
    fn();
  } catch (const FileFormatError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no FileFormatError thrown";
  return "";
}

TEST(TumIo, ReadsValuesSkippingCommentsAndBlankLines) {
  const std::string path = WriteFile("ok.txt",
                                     "# timestamp tx ty tz qx qy qz qw\n"
                                     "\n"
                                     "1403715274.30214 0.5 -1.25 2 0 0 0.7071067811865476 "
                                     "0.7071067811865476\r\n"
                                     "   # indented comment\n"
                                     "1403715274.40214\t1e-3 2 3 0 0 0 1\n");
  const Trajectory traj = ReadTum(path);
  ASSERT_EQ(traj.size(), 2u);
  EXPECT_DOUBLE_EQ(traj.t_s[0], 1403715274.30214);
  EXPECT_DOUBLE_EQ(traj.t_s[1], 1403715274.40214);
  EXPECT_EQ(traj.p_w_b[0], Eigen::Vector3d(0.5, -1.25, 2.0));
  EXPECT_EQ(traj.p_w_b[1], Eigen::Vector3d(1e-3, 2.0, 3.0));
  // q = (x, y, z, w) = 90 deg about z: maps x to y.
  const Eigen::Vector3d x_rot = traj.q_w_b[0] * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((x_rot - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(traj.q_w_b[1].angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-15);
}

TEST(TumIo, WriteThenReadRoundTrips) {
  Trajectory traj;
  for (int i = 0; i < 50; ++i) {
    const double t = 1403715274.0 + 0.05 * i;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d(1, 2, 3).normalized()));
    traj.push_back(t, Eigen::Vector3d(std::sin(t), 100.0 * std::cos(0.1 * i), -0.001 * i), q);
  }
  const std::string path = ::testing::TempDir() + "/mdevio_eval_io_roundtrip.txt";
  WriteTum(path, traj);
  const Trajectory back = ReadTum(path);
  ASSERT_EQ(back.size(), traj.size());
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_NEAR(back.t_s[i], traj.t_s[i], 1e-6);  // 9 decimals; double resolves ~2e-7 s here
    EXPECT_NEAR((back.p_w_b[i] - traj.p_w_b[i]).norm(), 0.0, 1e-9);
    EXPECT_NEAR(back.q_w_b[i].angularDistance(traj.q_w_b[i]), 0.0, 1e-8);
  }
}

TEST(TumIo, MissingFileNamesTheFile) {
  const std::string msg = ErrorOf([] { ReadTum("/nonexistent/dir/est.txt"); });
  EXPECT_NE(msg.find("/nonexistent/dir/est.txt"), std::string::npos) << msg;
  EXPECT_NE(msg.find("cannot open"), std::string::npos) << msg;
}

TEST(TumIo, WrongColumnCountNamesFileAndLine) {
  const std::string path = WriteFile("cols.txt",
                                     "# header\n"
                                     "1 0 0 0 0 0 0 1\n"
                                     "2 0 0 0 0 0 1\n");
  const std::string msg = ErrorOf([&] { ReadTum(path); });
  EXPECT_NE(msg.find(path + ":3:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected 8 columns"), std::string::npos) << msg;
  EXPECT_NE(msg.find("found 7"), std::string::npos) << msg;
}

TEST(TumIo, NonNumericFieldNamesFieldAndLine) {
  const std::string path = WriteFile("nan_text.txt", "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 one\n");
  const std::string msg = ErrorOf([&] { ReadTum(path); });
  EXPECT_NE(msg.find(path + ":2:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'qw'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'one' is not a number"), std::string::npos) << msg;

  // Trailing garbage after a number is not a number either.
  const std::string path2 = WriteFile("garbage.txt", "1 0 0 0.5m 0 0 0 1\n");
  const std::string msg2 = ErrorOf([&] { ReadTum(path2); });
  EXPECT_NE(msg2.find(path2 + ":1:"), std::string::npos) << msg2;
  EXPECT_NE(msg2.find("'tz'"), std::string::npos) << msg2;
}

TEST(TumIo, NonFiniteValueIsRejected) {
  const std::string path = WriteFile("inf.txt", "1 0 nan 0 0 0 0 1\n");
  const std::string msg = ErrorOf([&] { ReadTum(path); });
  EXPECT_NE(msg.find(path + ":1:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'ty'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not finite"), std::string::npos) << msg;
}

TEST(TumIo, NonIncreasingTimestampsNameTheLine) {
  const std::string path = WriteFile("mono.txt",
                                     "1.0 0 0 0 0 0 0 1\n"
                                     "2.0 0 0 0 0 0 0 1\n"
                                     "2.0 0 0 0 0 0 0 1\n");
  const std::string msg = ErrorOf([&] { ReadTum(path); });
  EXPECT_NE(msg.find(path + ":3:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not greater than the previous timestamp"), std::string::npos) << msg;

  const std::string back = WriteFile("back.txt", "5 0 0 0 0 0 0 1\n4 0 0 0 0 0 0 1\n");
  EXPECT_NE(ErrorOf([&] { ReadTum(back); }).find(back + ":2:"), std::string::npos);
}

TEST(TumIo, NonUnitQuaternionAndEmptyFileAreRejected) {
  const std::string path = WriteFile("quat.txt", "1 0 0 0 0 0 0 2\n");
  const std::string msg = ErrorOf([&] { ReadTum(path); });
  EXPECT_NE(msg.find(path + ":1:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unit quaternion"), std::string::npos) << msg;

  const std::string empty = WriteFile("empty.txt", "# only a comment\n");
  EXPECT_NE(ErrorOf([&] { ReadTum(empty); }).find("no poses"), std::string::npos);
}

TEST(EurocGroundTruthIo, ReadsNanosecondsAndWxyzOrder) {
  const std::string path = WriteFile(
      "euroc.csv",
      "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
      "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], "
      "b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
      "b_a_RS_S_z [m s^-2]\n"
      "1403715274302142976,0.878612,2.142470,0.947262,0.060514,-0.828459,-0.058956,-0.553641,"
      "0.009474,-0.014009,-0.002145,-0.002229,0.020700,0.076350,-0.012492,0.547666,0.068640\n"
      "1403715274307143168, 0.878658, 2.142398, 0.947252, 0.060571, -0.828433, -0.059051, "
      "-0.553664\n");
  const Trajectory traj = ReadEurocGroundTruth(path);
  ASSERT_EQ(traj.size(), 2u);
  EXPECT_NEAR(traj.t_s[0], 1403715274.302142976, 1e-6);
  EXPECT_NEAR(traj.t_s[1] - traj.t_s[0], 0.005000192, 1e-6);
  EXPECT_EQ(traj.p_w_b[0], Eigen::Vector3d(0.878612, 2.142470, 0.947262));
  // The file stores w first; Eigen's coeffs() are x y z w.
  const Eigen::Vector4d q_xyzw(-0.828459, -0.058956, -0.553641, 0.060514);
  EXPECT_NEAR((traj.q_w_b[0].coeffs() - q_xyzw.normalized()).norm(), 0.0, 1e-12);
}

TEST(EurocGroundTruthIo, BadRowsNameFileLineAndField) {
  const std::string header = "#timestamp, p_x, p_y, p_z, q_w, q_x, q_y, q_z\n";
  const std::string cols = WriteFile("euroc_cols.csv", header + "100,0,0,0,1,0,0\n");
  std::string msg = ErrorOf([&] { ReadEurocGroundTruth(cols); });
  EXPECT_NE(msg.find(cols + ":2:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at least 8 columns"), std::string::npos) << msg;

  const std::string stamp = WriteFile("euroc_stamp.csv", header + "1.5e9,0,0,0,1,0,0,0\n");
  msg = ErrorOf([&] { ReadEurocGroundTruth(stamp); });
  EXPECT_NE(msg.find(stamp + ":2:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'timestamp'"), std::string::npos) << msg;

  const std::string empty_field = WriteFile("euroc_field.csv", header + "100,0,,0,1,0,0,0\n");
  msg = ErrorOf([&] { ReadEurocGroundTruth(empty_field); });
  EXPECT_NE(msg.find("'p_y'"), std::string::npos) << msg;

  const std::string mono =
      WriteFile("euroc_mono.csv", header + "200,0,0,0,1,0,0,0\n100,0,0,0,1,0,0,0\n");
  msg = ErrorOf([&] { ReadEurocGroundTruth(mono); });
  EXPECT_NE(msg.find(mono + ":3:"), std::string::npos) << msg;
}

TEST(KittiIo, ReadsRowMajorPosesWithIndexStamps) {
  // Row 2: rotation of 90 deg about z, t = (1, 2, 3).
  const std::string path = WriteFile("kitti.txt",
                                     "1 0 0 0 0 1 0 0 0 0 1 0\n"
                                     "0 -1 0 1 1 0 0 2 0 0 1 3\n");
  const Trajectory traj = ReadKitti(path);
  ASSERT_EQ(traj.size(), 2u);
  EXPECT_EQ(traj.t_s[0], 0.0);
  EXPECT_EQ(traj.t_s[1], 1.0);
  EXPECT_EQ(traj.p_w_b[1], Eigen::Vector3d(1, 2, 3));
  const Eigen::Matrix3d R_expected =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR((traj.q_w_b[1].toRotationMatrix() - R_expected).norm(), 0.0, 1e-12);
}

TEST(KittiIo, RejectsBadRows) {
  const std::string cols = WriteFile("kitti_cols.txt", "1 0 0 0 0 1 0 0 0 0 1\n");
  std::string msg = ErrorOf([&] { ReadKitti(cols); });
  EXPECT_NE(msg.find(cols + ":1:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected 12 columns"), std::string::npos) << msg;

  const std::string notrot = WriteFile("kitti_rot.txt",
                                       "1 0 0 0 0 1 0 0 0 0 1 0\n"
                                       "2 0 0 0 0 1 0 0 0 0 1 0\n");
  msg = ErrorOf([&] { ReadKitti(notrot); });
  EXPECT_NE(msg.find(notrot + ":2:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a rotation"), std::string::npos) << msg;

  const std::string reflection = WriteFile("kitti_det.txt", "-1 0 0 0 0 1 0 0 0 0 1 0\n");
  EXPECT_NE(ErrorOf([&] { ReadKitti(reflection); }).find("not a rotation"), std::string::npos);
}

TEST(TrajectoryFormat, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(ParseTrajectoryFormat("tum"), TrajectoryFormat::kTum);
  EXPECT_EQ(ParseTrajectoryFormat("kitti"), TrajectoryFormat::kKitti);
  EXPECT_EQ(ParseTrajectoryFormat("euroc"), TrajectoryFormat::kEuroc);
  EXPECT_THROW(ParseTrajectoryFormat("csv"), std::invalid_argument);
}

TEST(TumIo, ReadsRealEurocGroundTruthInTumForm) {
  const std::string path =
      std::string(MDEVIO_SHARED_DATA) + "/trajectories/euroc/V1_01_easy_original.txt";
  if (!std::ifstream(path).good()) GTEST_SKIP() << "reference data not found: " << path;
  const Trajectory traj = ReadTum(path);
  ASSERT_GT(traj.size(), 1000u);
  EXPECT_DOUBLE_EQ(traj.t_s[0], 1403715274.30214);
  EXPECT_NEAR((traj.p_w_b[0] - Eigen::Vector3d(0.878612, 2.142470, 0.947262)).norm(), 0.0, 1e-12);
  // 200 Hz ground truth.
  EXPECT_NEAR(traj.DurationS() / static_cast<double>(traj.size() - 1), 0.005, 1e-4);
}

}  // namespace
}  // namespace evaluation
}  // namespace mdevio
