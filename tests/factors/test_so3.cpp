// so3.h: Exp/Log inverse pair, right Jacobians against numeric differences, and the
// tangent-to-ambient lift against Ceres' own quaternion manifold.
#include "mdevio/factors/so3.h"

#include <random>

#include <ceres/manifold.h>
#include <gtest/gtest.h>

namespace mdevio {
namespace {

Eigen::Vector3d RandomVector(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Eigen::Vector3d(u(rng), u(rng), u(rng));
}

TEST(So3, ExpLogRoundTrip) {
  std::mt19937 rng(1);
  for (double scale : {1e-9, 1e-4, 0.3, 1.5}) {
    for (int i = 0; i < 50; ++i) {
      const Eigen::Vector3d phi = RandomVector(rng, scale);
      EXPECT_NEAR((LogQ(ExpQ(phi)) - phi).norm(), 0.0, 1e-12 + 1e-12 * phi.norm());
      EXPECT_NEAR(ExpQ(phi).norm(), 1.0, 1e-14);
    }
  }
}

TEST(So3, ExpMatchesAngleAxis) {
  std::mt19937 rng(2);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d phi = RandomVector(rng, 2.0);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
    EXPECT_LT((ExpQ(phi).toRotationMatrix() - R).norm(), 1e-12);
  }
}

TEST(So3, LogPicksShortestRotation) {
  const Eigen::Vector3d phi(0.0, 0.0, 0.4);
  Eigen::Quaterniond q = ExpQ(phi);
  q.coeffs() *= -1.0;  // same rotation, other hemisphere
  EXPECT_LT((LogQ(q) - phi).norm(), 1e-12);
}

// Exp(phi + d) = Exp(phi) Exp(Jr d) to first order, and JrInv is its inverse.
TEST(So3, RightJacobiansMatchNumeric) {
  std::mt19937 rng(3);
  const double h = 1e-6;
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3d phi = RandomVector(rng, i < 5 ? 1e-6 : 1.2);
    Eigen::Matrix3d J_num;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = Eigen::Vector3d::Unit(k) * h;
      const Eigen::Vector3d plus = LogQ(ExpQ(phi).conjugate() * ExpQ(Eigen::Vector3d(phi + d)));
      const Eigen::Vector3d minus = LogQ(ExpQ(phi).conjugate() * ExpQ(Eigen::Vector3d(phi - d)));
      J_num.col(k) = (plus - minus) / (2 * h);
    }
    EXPECT_LT((RightJacobian(phi) - J_num).cwiseAbs().maxCoeff(), 1e-8);
    EXPECT_LT((RightJacobianInverse(phi) * RightJacobian(phi) - Eigen::Matrix3d::Identity())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-10);
  }
}

// The lift must turn a right-chart tangent Jacobian into an ambient one that Ceres'
// EigenQuaternionManifold (a left chart) maps back to the correct tangent Jacobian.
TEST(So3, AmbientLiftIsExactUnderCeresManifold) {
  std::mt19937 rng(4);
  ceres::EigenQuaternionManifold manifold;
  const double h = 1e-6;
  for (int i = 0; i < 30; ++i) {
    const Eigen::Quaterniond q = ExpQ(RandomVector(rng, 3.0));
    const Eigen::Vector3d p = RandomVector(rng, 5.0);
    // f(q) = R(q) p. Right-chart tangent Jacobian: -R [p]x.
    const Eigen::Matrix3d J_right = -q.toRotationMatrix() * Skew(p);
    const Eigen::Matrix<double, 3, 4> J_ambient = J_right * RightTangentToAmbient(q);
    Eigen::Matrix<double, 4, 3, Eigen::RowMajor> P;
    manifold.PlusJacobian(q.coeffs().data(), P.data());
    const Eigen::Matrix3d J_analytic = J_ambient * P;
    Eigen::Matrix3d J_num;
    for (int k = 0; k < 3; ++k) {
      Eigen::Quaterniond qp, qm;
      const Eigen::Vector3d d = Eigen::Vector3d::Unit(k) * h;
      const Eigen::Vector3d md = -d;
      manifold.Plus(q.coeffs().data(), d.data(), qp.coeffs().data());
      manifold.Plus(q.coeffs().data(), md.data(), qm.coeffs().data());
      J_num.col(k) = (qp.toRotationMatrix() * p - qm.toRotationMatrix() * p) / (2 * h);
    }
    EXPECT_LT((J_analytic - J_num).cwiseAbs().maxCoeff(), 1e-8);
    // The lifted Jacobian has no radial component.
    EXPECT_LT((J_ambient * q.coeffs()).norm(), 1e-12);
  }
}

TEST(So3, RightPlusJacobianMatchesNumeric) {
  std::mt19937 rng(5);
  const double h = 1e-7;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Quaterniond q = ExpQ(RandomVector(rng, 3.0));
    Eigen::Matrix<double, 4, 3> J_num;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = Eigen::Vector3d::Unit(k) * h;
      J_num.col(k) =
          ((q * ExpQ(d)).coeffs() - (q * ExpQ(Eigen::Vector3d(-d))).coeffs()) / (2 * h);
    }
    EXPECT_LT((RightPlusJacobian(q) - J_num).cwiseAbs().maxCoeff(), 1e-8);
  }
}

}  // namespace
}  // namespace mdevio
