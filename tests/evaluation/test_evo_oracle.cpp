// Oracle: evo's stored APE/RPE results on KITTI 00 (ORB-SLAM estimate), ../shared/data/evo_kitti00.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "mdevio/evaluation/association.h"
#include "mdevio/evaluation/ate.h"
#include "mdevio/evaluation/rpe.h"
#include "mdevio/evaluation/trajectory_io.h"

namespace mdevio {
namespace evaluation {
namespace {

const std::string kDir = std::string(MDEVIO_SHARED_DATA) + "/evo_kitti00";

bool OracleAvailable() { return std::ifstream(kDir + "/KITTI_00_gt.txt").good(); }

TEST(EvoOracle, ApeSe3TranslationMatchesEvo) {
  if (!OracleAvailable()) GTEST_SKIP() << "evo oracle data not found in " << kDir;
  const Trajectory gt = ReadKitti(kDir + "/KITTI_00_gt.txt");
  const Trajectory est = ReadKitti(kDir + "/KITTI_00_ORB.txt");
  ASSERT_EQ(gt.size(), 4541u);
  ASSERT_EQ(est.size(), 4541u);
  AssociationOptions assoc_options;
  assoc_options.max_gap_s = 1.5;  // KITTI stamps are pose indices, 1 s apart
  const Association assoc = Associate(gt, est, assoc_options);
  ASSERT_EQ(assoc.gt_est_indices.size(), 4541u);  // KITTI poses match by index
  EXPECT_DOUBLE_EQ(assoc.coverage, 1.0);
  const AssociatedTrajectories m = SelectAssociated(gt, est, assoc);

  AlignmentOptions align;
  align.type = AlignmentType::kSE3;
  const AteResult ate = ComputeAte(m.gt, m.est, align);
  // expected_ape_se3_trans.json
  EXPECT_NEAR(ate.translation_m.rmse, 1.3034497145650266, 1e-6);
  EXPECT_NEAR(ate.translation_m.mean, 1.1569971285389768, 1e-6);
  EXPECT_NEAR(ate.translation_m.median, 1.065624769555848, 1e-6);
  EXPECT_NEAR(ate.translation_m.max, 3.587949120678954, 1e-6);
  EXPECT_NEAR(ate.translation_m.min, 0.06931322021483087, 1e-6);
  EXPECT_NEAR(ate.translation_m.std, 0.6002822693968323, 1e-6);
  EXPECT_NEAR(ate.translation_m.sse, 7715.073440292808, 1e-3);
}

TEST(EvoOracle, Rpe10mTranslationMatchesEvo) {
  if (!OracleAvailable()) GTEST_SKIP() << "evo oracle data not found in " << kDir;
  const Trajectory gt = ReadKitti(kDir + "/KITTI_00_gt.txt");
  const Trajectory est = ReadKitti(kDir + "/KITTI_00_ORB.txt");
  const AssociatedTrajectories m = SelectAssociated(gt, est, Associate(gt, est));

  RpeOptions options;
  options.delta_m = 10.0;
  options.pairs_from_gt = false;
  const RpeResult rpe = ComputeRpe(m.gt, m.est, options);  // not aligned
  // expected_rpe_10m_trans.json
  EXPECT_NEAR(rpe.translation_m.rmse, 0.22626134329310163, 1e-6);
  EXPECT_NEAR(rpe.translation_m.mean, 0.16901737200653275, 1e-6);
  EXPECT_NEAR(rpe.translation_m.median, 0.13848432516645606, 1e-6);
  EXPECT_NEAR(rpe.translation_m.max, 1.2722090778658726, 1e-6);
  EXPECT_NEAR(rpe.translation_m.min, 0.025322719660754993, 1e-6);
  EXPECT_NEAR(rpe.translation_m.std, 0.1504238127053164, 1e-6);
  // sse / rmse^2 is the number of pairs evo compared.
  EXPECT_EQ(rpe.pairs.size(), 353u);
}

}  // namespace
}  // namespace evaluation
}  // namespace mdevio
