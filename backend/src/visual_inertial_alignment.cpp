#include "mdevio/backend/visual_inertial_alignment.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>

#include "mdevio/factors/so3.h"

namespace mdevio::backend {
namespace {

void CheckPreintegrations(const std::vector<std::shared_ptr<ImuPreintegration>>& pre,
                          size_t num_frames, const char* caller) {
  if (pre.size() != num_frames) {
    std::ostringstream os;
    os << caller << ": " << num_frames << " frames but " << pre.size()
       << " preintegrations (need one per frame, entry 0 unused)";
    throw std::invalid_argument(os.str());
  }
  if (num_frames < 2) {
    throw std::invalid_argument(std::string(caller) + ": need at least 2 frames, got " +
                                std::to_string(num_frames));
  }
  for (size_t k = 1; k < pre.size(); ++k) {
    if (!pre[k]) {
      std::ostringstream os;
      os << caller << ": preintegration " << k << " (frame " << k - 1 << " -> " << k
         << ") is null";
      throw std::invalid_argument(os.str());
    }
  }
}

// Linear system for [v_0 .. v_{N-1}, y, s] with gravity g = g_offset + G_map y.
struct AlignmentSystem {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
};

AlignmentSystem BuildSystem(const std::vector<Eigen::Matrix3d>& R_c0_b,
                            const std::vector<Eigen::Vector3d>& p_c0_c, const Eigen::Vector3d& p_b_c,
                            const std::vector<std::shared_ptr<ImuPreintegration>>& pre,
                            const Eigen::Vector3d& bg, const Eigen::Vector3d& g_offset,
                            const Eigen::MatrixXd& G_map) {
  const int N = static_cast<int>(R_c0_b.size());
  const int K = static_cast<int>(G_map.cols());
  const int cols = 3 * N + K + 1, s_col = 3 * N + K;
  AlignmentSystem sys;
  sys.A = Eigen::MatrixXd::Zero(6 * (N - 1), cols);
  sys.b = Eigen::VectorXd::Zero(6 * (N - 1));
  const Eigen::Vector3d ba = Eigen::Vector3d::Zero();
  for (int j = 1; j < N; ++j) {
    const int i = j - 1, r = 6 * i;
    const double T = pre[j]->sum_dt();
    const Eigen::Vector3d alpha = pre[j]->CorrectedDeltaP(ba, bg);
    const Eigen::Vector3d beta = pre[j]->CorrectedDeltaV(ba, bg);
    const Eigen::Matrix3d& R_i = R_c0_b[i];
    // Position: s dp - T v_i - T^2/2 g = R_i alpha + (R_j - R_i) p_b_c.
    sys.A.block<3, 3>(r, 3 * i) = -T * Eigen::Matrix3d::Identity();
    if (K > 0) sys.A.block(r, 3 * N, 3, K) = -0.5 * T * T * G_map;
    sys.A.block<3, 1>(r, s_col) = p_c0_c[j] - p_c0_c[i];
    sys.b.segment<3>(r) = R_i * alpha + (R_c0_b[j] - R_i) * p_b_c + 0.5 * T * T * g_offset;
    // Velocity: v_j - v_i - T g = R_i beta.
    sys.A.block<3, 3>(r + 3, 3 * i) = -Eigen::Matrix3d::Identity();
    sys.A.block<3, 3>(r + 3, 3 * j) = Eigen::Matrix3d::Identity();
    if (K > 0) sys.A.block(r + 3, 3 * N, 3, K) = -T * G_map;
    sys.b.segment<3>(r + 3) = R_i * beta + T * g_offset;
  }
  return sys;
}

// Least-squares solution; false if the system is rank deficient.
bool SolveLeastSquares(const AlignmentSystem& sys, Eigen::VectorXd* x) {
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(sys.A);
  if (qr.rank() < sys.A.cols()) return false;
  *x = qr.solve(sys.b);
  return x->allFinite();
}

// Orthonormal basis (3x2) of the plane orthogonal to the unit vector a.
Eigen::Matrix<double, 3, 2> TangentBasis(const Eigen::Vector3d& a) {
  const Eigen::Vector3d helper =
      std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d b1 = (helper - a * a.dot(helper)).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = b1;
  B.col(1) = a.cross(b1);
  return B;
}

}  // namespace

GyroBiasResult EstimateGyroBias(
    const std::vector<Eigen::Quaterniond>& q_c0_b,
    const std::vector<std::shared_ptr<ImuPreintegration>>& pre,
    const InitializerOptions& options) {
  CheckPreintegrations(pre, q_c0_b.size(), "EstimateGyroBias");
  GyroBiasResult result;
  const int N = static_cast<int>(q_c0_b.size());
  Eigen::Vector3d bg = pre[1]->bg_lin();
  for (int it = 0; it < options.gyro_bias_iterations; ++it) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (int j = 1; j < N; ++j) {
      const Eigen::Quaterniond q_ij = q_c0_b[j - 1].conjugate() * q_c0_b[j];
      // gamma(bg + d) ~ gamma(bg) Exp(J d), so J d ~ Log(gamma(bg)^-1 q_ij).
      const Eigen::Vector3d r = LogQ(Eigen::Quaterniond(pre[j]->CorrectedDeltaQ(bg).conjugate() * q_ij));
      const Eigen::Matrix3d J = pre[j]->bias_jacobian().block<3, 3>(kImuR, 3);
      H += J.transpose() * J;
      g += J.transpose() * r;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) {
      result.failure_reason = "gyro bias: rotation system is singular";
      return result;
    }
    bg += ldlt.solve(g);
    if (!bg.allFinite() || bg.norm() > options.max_gyro_bias) {
      std::ostringstream os;
      os << "gyro bias: |bg| = " << bg.norm() << " rad/s exceeds max_gyro_bias = "
         << options.max_gyro_bias;
      result.failure_reason = os.str();
      result.bg = bg;
      return result;
    }
    // Re-linearize every preintegration at the new bias (ba is not estimated: 0).
    for (int j = 1; j < N; ++j) pre[j]->Repropagate(Eigen::Vector3d::Zero(), bg);
  }
  double sum_sq = 0.0;
  for (int j = 1; j < N; ++j) {
    const Eigen::Quaterniond q_ij = q_c0_b[j - 1].conjugate() * q_c0_b[j];
    sum_sq += LogQ(Eigen::Quaterniond(pre[j]->CorrectedDeltaQ(bg).conjugate() * q_ij)).squaredNorm();
  }
  result.rotation_rms_rad = std::sqrt(sum_sq / (N - 1));
  result.bg = bg;
  result.success = true;
  return result;
}

AlignmentResult AlignVisualInertial(
    const std::vector<Eigen::Isometry3d>& T_c0_c, const Eigen::Isometry3d& T_b_c,
    const std::vector<std::shared_ptr<ImuPreintegration>>& pre,
    const InitializerOptions& options) {
  CheckPreintegrations(pre, T_c0_c.size(), "AlignVisualInertial");
  AlignmentResult result;
  const int N = static_cast<int>(T_c0_c.size());
  const Eigen::Matrix3d R_b_c = T_b_c.linear();
  const Eigen::Vector3d p_b_c = T_b_c.translation();
  std::vector<Eigen::Matrix3d> R_c0_b(N);
  std::vector<Eigen::Quaterniond> q_c0_b(N);
  std::vector<Eigen::Vector3d> p_c0_c(N);
  for (int k = 0; k < N; ++k) {
    R_c0_b[k] = T_c0_c[k].linear() * R_b_c.transpose();
    q_c0_b[k] = Eigen::Quaterniond(R_c0_b[k]).normalized();
    p_c0_c[k] = T_c0_c[k].translation();
  }

  // 1. Gyroscope bias.
  const GyroBiasResult gyro = EstimateGyroBias(q_c0_b, pre, options);
  result.bg = gyro.bg;
  if (!gyro.success) {
    result.failure_reason = gyro.failure_reason;
    return result;
  }
  const Eigen::Vector3d& bg = gyro.bg;
  const double G = options.gravity_magnitude;

  // 2. Velocities, gravity and scale, unconstrained.
  Eigen::VectorXd x;
  AlignmentSystem sys = BuildSystem(R_c0_b, p_c0_c, p_b_c, pre, bg, Eigen::Vector3d::Zero(),
                                    Eigen::MatrixXd::Identity(3, 3));
  if (!SolveLeastSquares(sys, &x)) {
    result.failure_reason = "alignment: velocity/gravity/scale system is rank deficient";
    return result;
  }
  result.gravity_c0_linear = x.segment<3>(3 * N);
  result.scale_linear = x(3 * N + 3);
  if (!(result.scale_linear > options.min_scale)) {
    std::ostringstream os;
    os << "alignment: scale " << result.scale_linear << " <= min_scale = " << options.min_scale;
    result.failure_reason = os.str();
    return result;
  }
  if (!(std::abs(result.gravity_c0_linear.norm() - G) <= options.max_gravity_magnitude_error)) {
    std::ostringstream os;
    os << "alignment: |g| = " << result.gravity_c0_linear.norm() << " m/s^2, more than "
       << "max_gravity_magnitude_error = " << options.max_gravity_magnitude_error << " from "
       << G;
    result.failure_reason = os.str();
    return result;
  }

  // 3. Gravity refinement on the sphere |g| = G.
  Eigen::Vector3d g_hat = result.gravity_c0_linear.normalized();
  for (int it = 0; it < options.gravity_refinement_iterations; ++it) {
    const Eigen::Matrix<double, 3, 2> B = TangentBasis(g_hat);
    sys = BuildSystem(R_c0_b, p_c0_c, p_b_c, pre, bg, G * g_hat, B);
    if (!SolveLeastSquares(sys, &x)) {
      result.failure_reason = "alignment: gravity refinement system is rank deficient";
      return result;
    }
    g_hat = (G * g_hat + B * x.segment<2>(3 * N)).normalized();
  }
  sys = BuildSystem(R_c0_b, p_c0_c, p_b_c, pre, bg, G * g_hat, Eigen::MatrixXd::Zero(3, 0));
  if (!SolveLeastSquares(sys, &x)) {
    result.failure_reason = "alignment: fixed-gravity system is rank deficient";
    return result;
  }
  result.gravity_c0 = G * g_hat;
  result.scale = x(3 * N);
  result.residual_rms = std::sqrt((sys.A * x - sys.b).squaredNorm() / sys.b.size());
  result.v_c0_b.resize(N);
  for (int k = 0; k < N; ++k) result.v_c0_b[k] = x.segment<3>(3 * k);
  if (!(result.scale > options.min_scale)) {
    std::ostringstream os;
    os << "alignment: refined scale " << result.scale << " <= min_scale = " << options.min_scale;
    result.failure_reason = os.str();
    return result;
  }
  if (!(result.residual_rms <= options.max_alignment_rms)) {
    std::ostringstream os;
    os << "alignment: residual RMS " << result.residual_rms
       << " > max_alignment_rms = " << options.max_alignment_rms
       << " (vision and IMU motion disagree)";
    result.failure_reason = os.str();
    return result;
  }
  result.success = true;
  return result;
}

}  // namespace mdevio::backend
