// Shared checks for cost functions: analytic Jacobians against central
// differences taken on each block's manifold, and against another cost
// function (typically the AutoDiff one of the same residual).
//
// Both compare tangent-space Jacobians J_ambient · PlusJacobian, so a factor
// passes only if its ambient Jacobian is right on the manifold Ceres uses.
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include <Eigen/Core>
#include <ceres/cost_function.h>
#include <ceres/manifold.h>
#include <gtest/gtest.h>

namespace mdevio::test {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Tangent-space Jacobians of `f` at `params`; manifolds[i] == nullptr means Euclidean.
inline bool TangentJacobians(const ceres::CostFunction& f, const std::vector<double*>& params,
                             const std::vector<const ceres::Manifold*>& manifolds,
                             Eigen::VectorXd* residual, std::vector<Eigen::MatrixXd>* J_tangent) {
  const auto& sizes = f.parameter_block_sizes();
  const int m = f.num_residuals();
  std::vector<RowMatrix> J_ambient(sizes.size());
  std::vector<double*> J_ptrs(sizes.size());
  for (size_t i = 0; i < sizes.size(); ++i) {
    J_ambient[i].resize(m, sizes[i]);
    J_ptrs[i] = J_ambient[i].data();
  }
  residual->resize(m);
  if (!f.Evaluate(params.data(), residual->data(), J_ptrs.data())) return false;
  J_tangent->clear();
  for (size_t i = 0; i < sizes.size(); ++i) {
    const ceres::Manifold* man = manifolds.empty() ? nullptr : manifolds[i];
    if (man == nullptr) {
      J_tangent->push_back(J_ambient[i]);
    } else {
      RowMatrix P(man->AmbientSize(), man->TangentSize());
      man->PlusJacobian(params[i], P.data());
      J_tangent->push_back(J_ambient[i] * P);
    }
  }
  return true;
}

// Central differences of the residual on each block's manifold.
inline std::vector<Eigen::MatrixXd> NumericTangentJacobians(
    const ceres::CostFunction& f, const std::vector<double*>& params,
    const std::vector<const ceres::Manifold*>& manifolds, double step) {
  const auto& sizes = f.parameter_block_sizes();
  const int m = f.num_residuals();
  std::vector<Eigen::MatrixXd> out;
  for (size_t i = 0; i < sizes.size(); ++i) {
    const ceres::Manifold* man = manifolds.empty() ? nullptr : manifolds[i];
    const int n_amb = sizes[i];
    const int n_tan = man ? man->TangentSize() : n_amb;
    Eigen::MatrixXd J(m, n_tan);
    std::vector<double> x0(params[i], params[i] + n_amb);
    std::vector<double> xp(n_amb);
    for (int k = 0; k < n_tan; ++k) {
      Eigen::VectorXd r_plus(m), r_minus(m);
      for (int sgn : {+1, -1}) {
        Eigen::VectorXd delta = Eigen::VectorXd::Zero(n_tan);
        delta[k] = sgn * step;
        if (man) {
          man->Plus(x0.data(), delta.data(), xp.data());
        } else {
          for (int a = 0; a < n_amb; ++a) xp[a] = x0[a] + delta[a];
        }
        std::copy(xp.begin(), xp.end(), params[i]);
        Eigen::VectorXd& r = sgn > 0 ? r_plus : r_minus;
        f.Evaluate(params.data(), r.data(), nullptr);
      }
      J.col(k) = (r_plus - r_minus) / (2.0 * step);
    }
    std::copy(x0.begin(), x0.end(), params[i]);
    out.push_back(J);
  }
  return out;
}

// |A - B| <= tol · max(1, |B|_max), elementwise, per block.
inline ::testing::AssertionResult JacobiansClose(const std::vector<Eigen::MatrixXd>& A,
                                                 const std::vector<Eigen::MatrixXd>& B,
                                                 double tol) {
  if (A.size() != B.size()) return ::testing::AssertionFailure() << "block count differs";
  for (size_t i = 0; i < A.size(); ++i) {
    if (A[i].rows() != B[i].rows() || A[i].cols() != B[i].cols())
      return ::testing::AssertionFailure() << "block " << i << " shape differs";
    const double scale = std::max(1.0, B[i].cwiseAbs().maxCoeff());
    const double err = (A[i] - B[i]).cwiseAbs().maxCoeff();
    if (!(err <= tol * scale)) {
      std::ostringstream os;
      os << "block " << i << ": max |diff| = " << err << " > " << tol * scale << "\nA =\n"
         << A[i] << "\nB =\n"
         << B[i];
      return ::testing::AssertionFailure() << os.str();
    }
  }
  return ::testing::AssertionSuccess();
}

// Analytic (tangent) Jacobians of f against numeric ones on the manifold.
inline ::testing::AssertionResult CheckAgainstNumeric(
    const ceres::CostFunction& f, std::vector<double*> params,
    const std::vector<const ceres::Manifold*>& manifolds, double step, double tol) {
  Eigen::VectorXd r;
  std::vector<Eigen::MatrixXd> J;
  if (!TangentJacobians(f, params, manifolds, &r, &J))
    return ::testing::AssertionFailure() << "Evaluate returned false";
  return JacobiansClose(J, NumericTangentJacobians(f, params, manifolds, step), tol);
}

// Residuals and tangent Jacobians of two cost functions on the same point.
inline ::testing::AssertionResult CheckAgainstReference(
    const ceres::CostFunction& f, const ceres::CostFunction& reference,
    std::vector<double*> params, const std::vector<const ceres::Manifold*>& manifolds,
    double tol) {
  Eigen::VectorXd r_f, r_ref;
  std::vector<Eigen::MatrixXd> J_f, J_ref;
  if (!TangentJacobians(f, params, manifolds, &r_f, &J_f))
    return ::testing::AssertionFailure() << "Evaluate returned false";
  if (!TangentJacobians(reference, params, manifolds, &r_ref, &J_ref))
    return ::testing::AssertionFailure() << "reference Evaluate returned false";
  const double r_err = (r_f - r_ref).cwiseAbs().maxCoeff();
  if (!(r_err <= tol * std::max(1.0, r_ref.cwiseAbs().maxCoeff())))
    return ::testing::AssertionFailure() << "residuals differ by " << r_err << "\n"
                                         << r_f.transpose() << "\n"
                                         << r_ref.transpose();
  return JacobiansClose(J_f, J_ref, tol);
}

}  // namespace mdevio::test
