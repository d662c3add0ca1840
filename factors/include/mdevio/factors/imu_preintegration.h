// IMU preintegration between two keyframes i and j: midpoint integration of
// the raw samples into the deltas (alpha, beta, gamma) = (position, velocity,
// rotation) expressed in body frame i, with gravity left out, plus the 15x15
// Jacobian for first-order bias correction and the 15x15 covariance.
//
// Chart: gamma_true = gamma · Exp(δθ) (right perturbation, as so3.h); the
// 15-dim error state is ordered [δp δθ δv δba δbg], the residual order of ImuFactor.
//
// Worked example (see docs/imu_preintegration.md):
//   ImuNoiseParams noise;                         // EuRoC defaults, continuous densities
//   ImuPreintegration pre(noise, acc0, gyr0, ba, bg);
//   for (...) pre.Integrate(dt, acc, gyr);        // dt in seconds, > 0, any spacing
//   pre.Finalize();                               // caches the square-root information
//   // or, from timestamped samples and an interval [t0_ns, t1_ns]:
//   auto pre2 = IntegrateImuInterval(samples, t0_ns, t1_ns, noise, ba, bg);
// Pitfalls:
//   - Noise values are continuous-time densities (Kalibr / EuRoC sensor.yaml);
//     do not pre-divide by sqrt(dt).
//   - Between solves, call Repropagate() when NeedsRepropagation() says so; the
//     factor never re-propagates inside Evaluate (Evaluate is const and may run
//     on several threads).
//   - Thread safety: const methods never mutate; Integrate, Finalize and
//     Repropagate must not run while a solver evaluates a factor that holds this object.
#pragma once

#include <cmath>
#include <cstdint>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "mdevio/factors/so3.h"

namespace mdevio {

// Continuous-time IMU noise model and re-propagation policy.
struct ImuNoiseParams {
  // Defaults: EuRoC MAV ADIS16448 sensor.yaml.
  double acc_n = 2.0e-3;    // accelerometer white noise density, m/s^2/sqrt(Hz)
  double gyr_n = 1.6968e-4;  // gyroscope white noise density, rad/s/sqrt(Hz)
  double acc_w = 3.0e-3;    // accelerometer bias random walk, m/s^3/sqrt(Hz)
  double gyr_w = 1.9393e-5;  // gyroscope bias random walk, rad/s^2/sqrt(Hz)
  Eigen::Vector3d gravity_w{0.0, 0.0, -9.81};  // m/s^2, world frame (z up)
  // Re-propagate when the bias estimate moved further than this from the
  // linearization point; first-order correction is good well inside these.
  double repropagate_ba_threshold = 0.10;  // m/s^2
  double repropagate_bg_threshold = 0.01;  // rad/s

  // Throws std::invalid_argument naming the field.
  void Validate() const {
    auto check = [](double value, const char* name) {
      if (!(std::isfinite(value) && value > 0.0)) {
        std::ostringstream os;
        os << "ImuNoiseParams." << name << " must be positive and finite (got " << value << ")";
        throw std::invalid_argument(os.str());
      }
    };
    check(acc_n, "acc_n");
    check(gyr_n, "gyr_n");
    check(acc_w, "acc_w");
    check(gyr_w, "gyr_w");
    check(repropagate_ba_threshold, "repropagate_ba_threshold");
    check(repropagate_bg_threshold, "repropagate_bg_threshold");
    if (!gravity_w.allFinite()) {
      throw std::invalid_argument("ImuNoiseParams.gravity_w must be finite");
    }
  }
};

// One raw IMU reading: specific force (m/s^2) and angular rate (rad/s) in the body frame.
struct ImuSample {
  int64_t t_ns = 0;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyr = Eigen::Vector3d::Zero();
};

// Navigation state used by Predict(); biases are carried unchanged.
struct ImuState {
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
  Eigen::Vector3d ba = Eigen::Vector3d::Zero();
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();
};

// Offsets of the error-state blocks [δp δθ δv δba δbg].
enum ImuStateIndex : int { kImuP = 0, kImuR = 3, kImuV = 6, kImuBa = 9, kImuBg = 12 };

class ImuPreintegration {
 public:
  using Mat15 = Eigen::Matrix<double, 15, 15>;

  // acc0/gyr0: the sample at the start of the interval (time of frame i).
  ImuPreintegration(const ImuNoiseParams& params, const Eigen::Vector3d& acc0,
                    const Eigen::Vector3d& gyr0, const Eigen::Vector3d& ba_lin,
                    const Eigen::Vector3d& bg_lin)
      : params_(params), acc0_(acc0), gyr0_(gyr0) {
    params_.Validate();
    CheckFinite(acc0, "acc0");
    CheckFinite(gyr0, "gyr0");
    CheckFinite(ba_lin, "ba_lin");
    CheckFinite(bg_lin, "bg_lin");
    Reset(ba_lin, bg_lin);
  }

  // Integrates the next sample, dt seconds after the previous one (any dt > 0).
  void Integrate(double dt, const Eigen::Vector3d& acc, const Eigen::Vector3d& gyr) {
    if (!(std::isfinite(dt) && dt > 0.0)) {
      std::ostringstream os;
      os << "ImuPreintegration::Integrate: dt must be positive and finite (got " << dt
         << " s, sample " << steps_.size() + 1 << ")";
      throw std::invalid_argument(os.str());
    }
    CheckFinite(acc, "acc");
    CheckFinite(gyr, "gyr");
    steps_.push_back(Step{dt, acc, gyr});
    Propagate(dt, acc, gyr);
    finalized_ = false;
  }

  // Caches the square-root information; call once after the last Integrate().
  void Finalize() {
    if (finalized_) return;
    if (steps_.empty()) {
      throw std::logic_error("ImuPreintegration::Finalize: no samples integrated");
    }
    // Symmetrize away round-off before the factorizations.
    const Mat15 P_full = covariance();
    const Mat15 P = 0.5 * (P_full + P_full.transpose());
    // U upper triangular with U^T U = P^-1 (|U r|^2 = r^T P^-1 r), without
    // forming P^-1: Cholesky of the index-reversed P gives P = Ũ Ũ^T with Ũ upper
    // triangular, and U = Ũ^-1. The same U as LLT(P^-1).matrixU(), one factorization.
    Eigen::LLT<Mat15> llt(P.reverse());
    if (llt.info() != Eigen::Success) {
      throw std::runtime_error(
          "ImuPreintegration::Finalize: covariance is not positive definite");
    }
    const Mat15 U_tilde = Mat15(llt.matrixL()).reverse();
    sqrt_information_ = U_tilde.triangularView<Eigen::Upper>().solve(Mat15::Identity());
    // U times d[r_p r_θ r_v r_ba r_bg]/d(ba_i, bg_i) without the r_θ row (which
    // depends on the state): constant, since the bias correction is linear.
    Eigen::Matrix<double, 15, 6> D = Eigen::Matrix<double, 15, 6>::Zero();
    D.block<3, 6>(kImuP, 0) = -J_b_.block<3, 6>(kImuP, 0);
    D.block<3, 6>(kImuV, 0) = -J_b_.block<3, 6>(kImuV, 0);
    D.block<6, 6>(kImuBa, 0) = -Eigen::Matrix<double, 6, 6>::Identity();
    whitened_bias_jacobian_.noalias() = sqrt_information_ * D;
    finalized_ = true;
  }

  // Re-integrates all stored samples about new linearization biases.
  void Repropagate(const Eigen::Vector3d& ba_lin, const Eigen::Vector3d& bg_lin) {
    CheckFinite(ba_lin, "ba_lin");
    CheckFinite(bg_lin, "bg_lin");
    Reset(ba_lin, bg_lin);
    for (const Step& s : steps_) Propagate(s.dt, s.acc, s.gyr);
    if (!steps_.empty()) Finalize();
  }

  bool NeedsRepropagation(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
    return (ba - ba_lin_).norm() > params_.repropagate_ba_threshold ||
           (bg - bg_lin_).norm() > params_.repropagate_bg_threshold;
  }

  // First-order bias-corrected deltas for biases (ba, bg) (eq. of the IMU residual).
  Eigen::Vector3d CorrectedDeltaP(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
    return delta_p_ + J_b_.block<3, 3>(kImuP, 0) * (ba - ba_lin_) +
           J_b_.block<3, 3>(kImuP, 3) * (bg - bg_lin_);
  }
  Eigen::Vector3d CorrectedDeltaV(const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) const {
    return delta_v_ + J_b_.block<3, 3>(kImuV, 0) * (ba - ba_lin_) +
           J_b_.block<3, 3>(kImuV, 3) * (bg - bg_lin_);
  }
  Eigen::Quaterniond CorrectedDeltaQ(const Eigen::Vector3d& bg) const {
    const Eigen::Vector3d phi = J_b_.block<3, 3>(kImuR, 3) * (bg - bg_lin_);
    return (delta_q_ * ExpQ(phi)).normalized();
  }

  // State at j from the state at i, with the bias-corrected deltas for state_i's biases.
  ImuState Predict(const ImuState& state_i) const {
    const double T = sum_dt_;
    const Eigen::Quaterniond q_i = state_i.q_w_b.normalized();
    ImuState s;
    s.p_w_b = state_i.p_w_b + state_i.v_w * T + 0.5 * params_.gravity_w * T * T +
              q_i * CorrectedDeltaP(state_i.ba, state_i.bg);
    s.v_w = state_i.v_w + params_.gravity_w * T + q_i * CorrectedDeltaV(state_i.ba, state_i.bg);
    s.q_w_b = (q_i * CorrectedDeltaQ(state_i.bg)).normalized();
    s.ba = state_i.ba;
    s.bg = state_i.bg;
    return s;
  }

  const ImuNoiseParams& params() const { return params_; }
  double sum_dt() const { return sum_dt_; }
  int num_samples() const { return static_cast<int>(steps_.size()) + 1; }
  const Eigen::Vector3d& delta_p() const { return delta_p_; }
  const Eigen::Vector3d& delta_v() const { return delta_v_; }
  const Eigen::Quaterniond& delta_q() const { return delta_q_; }
  // d(δp δθ δv δba δbg)_j / d(δp δθ δv δba δbg)_i; columns 9..14 are the bias Jacobians.
  Mat15 jacobian() const {
    Mat15 J = Mat15::Identity();
    J.block<9, 3>(0, kImuR) = J_r_;
    J.block<3, 3>(kImuP, kImuV).diagonal().setConstant(sum_dt_);
    J.topRightCorner<9, 6>() = J_b_;
    return J;
  }
  // The bias columns of jacobian(): d[δp δθ δv]_j / d(δba, δbg) (9x6).
  const Eigen::Matrix<double, 9, 6>& bias_jacobian() const { return J_b_; }
  // Covariance of [δp δθ δv δba δbg]_j.
  Mat15 covariance() const {
    Mat15 P;
    P.topLeftCorner<9, 9>() = P_xx_;
    P.topRightCorner<9, 6>() = P_xb_;
    P.bottomLeftCorner<6, 9>() = P_xb_.transpose();
    P.bottomRightCorner<6, 6>() = P_bb_;
    return P;
  }
  const Eigen::Vector3d& ba_lin() const { return ba_lin_; }
  const Eigen::Vector3d& bg_lin() const { return bg_lin_; }
  bool finalized() const { return finalized_; }
  // Upper-triangular U with U^T U = covariance^-1; requires Finalize().
  const Mat15& sqrt_information() const {
    if (!finalized_) {
      throw std::logic_error(
          "ImuPreintegration::sqrt_information: call Finalize() after the last Integrate()");
    }
    return sqrt_information_;
  }
  // U · d[r_p 0 r_v r_ba r_bg]/d(ba_i, bg_i) (15x6), cached by Finalize for ImuFactor.
  const Eigen::Matrix<double, 15, 6>& whitened_bias_jacobian() const {
    (void)sqrt_information();  // same precondition
    return whitened_bias_jacobian_;
  }

 private:
  struct Step {
    double dt;
    Eigen::Vector3d acc;
    Eigen::Vector3d gyr;
  };
  using Mat3 = Eigen::Matrix3d;
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  using Mat96 = Eigen::Matrix<double, 9, 6>;

  static void CheckFinite(const Eigen::Vector3d& v, const char* name) {
    if (!v.allFinite()) {
      std::ostringstream os;
      os << "ImuPreintegration: " << name << " is not finite (" << v.transpose() << ")";
      throw std::invalid_argument(os.str());
    }
  }

  void Reset(const Eigen::Vector3d& ba_lin, const Eigen::Vector3d& bg_lin) {
    ba_lin_ = ba_lin;
    bg_lin_ = bg_lin;
    sum_dt_ = 0.0;
    delta_p_.setZero();
    delta_v_.setZero();
    delta_q_.setIdentity();
    J_r_.setZero();
    J_r_.middleRows<3>(3).setIdentity();
    J_b_.setZero();
    P_xx_.setZero();
    P_xb_.setZero();
    P_bb_.setZero();
    acc_prev_ = acc0_;
    gyr_prev_ = gyr0_;
    finalized_ = false;
  }

  // The error-state transition of one step is F = [A B; 0 I], A (9x9) acting
  // on [δp δθ δv] and B (9x6) on [δba δbg]:
  //   A = [I  (dt/2)·b  dt·I;  0  c  0;  0  b  I],  b = dt·dA/dδθ,  c = Exp(w dt)^T
  //   B = [(dt/2)·Bv;  Bθ;  Bv],  Bθ = [0  -Jr(w dt) dt]
  // where dA/dδθ, Bv = dt·[dA/dδba dA/dδbg] are derivatives of the midpoint
  // acceleration. The products below use these blocks instead of dense 15x15 ones.
  struct StepTransition {
    double dt;
    Mat3 b, c;
    Eigen::Matrix<double, 3, 6> Bv;
    Mat3 Bt;  // the δbg block of Bθ
  };

  // A·X for a 9xN matrix X.
  template <int N>
  static Eigen::Matrix<double, 9, N> ApplyA(const StepTransition& f,
                                            const Eigen::Matrix<double, 9, N>& X) {
    Eigen::Matrix<double, 9, N> Y;
    const Eigen::Matrix<double, 3, N> bXr = f.b * X.template middleRows<3>(3);
    Y.template topRows<3>() =
        X.template topRows<3>() + f.dt * X.template bottomRows<3>() + (0.5 * f.dt) * bXr;
    Y.template middleRows<3>(3).noalias() = f.c * X.template middleRows<3>(3);
    Y.template bottomRows<3>() = X.template bottomRows<3>() + bXr;
    return Y;
  }

  // B·X for a 6xN matrix X.
  template <int N>
  static Eigen::Matrix<double, 9, N> ApplyB(const StepTransition& f,
                                            const Eigen::Matrix<double, 6, N>& X) {
    Eigen::Matrix<double, 9, N> Y;
    Y.template bottomRows<3>().noalias() = f.Bv * X;
    Y.template topRows<3>() = (0.5 * f.dt) * Y.template bottomRows<3>();
    Y.template middleRows<3>(3).noalias() = f.Bt * X.template bottomRows<3>();
    return Y;
  }

  // One midpoint step from the previous sample to (acc1, gyr1), and the exact
  // linearization of that discrete step (so the bias correction is first-order exact).
  void Propagate(double dt, const Eigen::Vector3d& acc1, const Eigen::Vector3d& gyr1) {
    const Eigen::Vector3d a0 = acc_prev_ - ba_lin_;
    const Eigen::Vector3d a1 = acc1 - ba_lin_;
    const Eigen::Vector3d w = 0.5 * (gyr_prev_ + gyr1) - bg_lin_;
    const Eigen::Vector3d w_dt = w * dt;

    const Mat3 R = delta_q_.toRotationMatrix();
    const Eigen::Quaterniond dq = ExpQ(w_dt);
    const Mat3 R_inc = dq.toRotationMatrix();
    const Eigen::Vector3d R_inc_a1 = R_inc * a1;
    const Mat3 R1 = R * R_inc;
    const Eigen::Vector3d acc_mid = 0.5 * (R * a0 + R1 * a1);

    delta_p_ += delta_v_ * dt + 0.5 * dt * dt * acc_mid;
    delta_v_ += acc_mid * dt;
    delta_q_ = (delta_q_ * dq).normalized();
    sum_dt_ += dt;

    // Derivatives of the midpoint acceleration w.r.t. δθ, δba, δbg (times dt).
    StepTransition f;
    f.dt = dt;
    const Mat3 Jr_dt = RightJacobian(w_dt) * dt;
    f.b = (-0.5 * dt) * R * Skew(Eigen::Vector3d(a0 + R_inc_a1));
    f.c = R_inc.transpose();
    f.Bv.leftCols<3>() = (-0.5 * dt) * (R + R1);
    f.Bv.rightCols<3>().noalias() = (0.5 * dt) * R1 * Skew(a1) * Jr_dt;
    f.Bt = -Jr_dt;

    // Jacobian J <- F J. Its δp and δv columns stay [I 0 0 0 0] and
    // [T·I 0 I 0 0] for any motion, so only the δθ and bias columns evolve.
    J_r_ = ApplyA<3>(f, J_r_);
    J_b_ = ApplyA<6>(f, J_b_);
    J_b_.topRows<3>() += (0.5 * dt) * f.Bv;
    J_b_.block<3, 3>(kImuR, 3) += f.Bt;
    J_b_.bottomRows<3>() += f.Bv;

    // Covariance: P <- F P F^T + B Qd B^T + diag(0, Qw), with
    //   Pxx' = A Pxx A^T + B W^T + K B^T,  Pxb' = M = W + B Pbb,  K = M + B Qd,  W = A Pxb.
    // The white noise of the midpoint sample over this step has the continuous
    // density integrated over dt: variance sigma^2 / dt; it enters exactly like
    // a bias error (through B). Bias random walk increments: sigma_w^2 * dt.
    const Mat9 Yt = ApplyA<9>(f, P_xx_).transpose();
    const Mat96 W = ApplyA<6>(f, P_xb_);
    const Mat96 M = W + ApplyB<6>(f, P_bb_);
    // K = M + B Qd, Qd = diag(var_a I, var_g I): B Qd scales B's columns.
    const double var_a = params_.acc_n * params_.acc_n / dt;
    const double var_g = params_.gyr_n * params_.gyr_n / dt;
    Eigen::Matrix<double, 3, 6> BvQ;
    BvQ << var_a * f.Bv.leftCols<3>(), var_g * f.Bv.rightCols<3>();
    Mat96 K = M;
    K.topRows<3>() += (0.5 * dt) * BvQ;
    K.block<3, 3>(kImuR, 3) += var_g * f.Bt;
    K.bottomRows<3>() += BvQ;
    const Eigen::Matrix<double, 6, 9> Kt = K.transpose();
    Mat9 Pxx_new = ApplyA<9>(f, Yt);  // A Pxx A^T
    Pxx_new += ApplyB<9>(f, Eigen::Matrix<double, 6, 9>(W.transpose()));
    Pxx_new += ApplyB<9>(f, Kt).transpose();
    P_xx_ = Pxx_new;
    P_xb_ = M;
    // The midpoint map puts that noise into p and v fully correlated (p = dt/2 · v);
    // integrated continuous white noise adds sigma^2 dt^3 / 12 to p on top, which
    // also keeps a one-step covariance positive definite.
    P_xx_.block<3, 3>(kImuP, kImuP).diagonal().array() +=
        params_.acc_n * params_.acc_n * dt * dt * dt / 12.0;
    P_bb_.block<3, 3>(0, 0).diagonal().array() +=
        params_.acc_w * params_.acc_w * dt;
    P_bb_.block<3, 3>(3, 3).diagonal().array() +=
        params_.gyr_w * params_.gyr_w * dt;

    acc_prev_ = acc1;
    gyr_prev_ = gyr1;
  }

  ImuNoiseParams params_;
  Eigen::Vector3d acc0_, gyr0_;
  std::vector<Step> steps_;

  Eigen::Vector3d ba_lin_, bg_lin_;
  Eigen::Vector3d acc_prev_, gyr_prev_;
  double sum_dt_ = 0.0;
  Eigen::Vector3d delta_p_, delta_v_;
  Eigen::Quaterniond delta_q_;
  // Jacobian: the evolving δθ column block (rows p, θ, v) and the bias columns;
  // the other columns are fixed (see jacobian()).
  Eigen::Matrix<double, 9, 3> J_r_;
  Mat96 J_b_;
  // Covariance blocks over [δp δθ δv] (x) and [δba δbg] (b).
  Mat9 P_xx_;
  Mat96 P_xb_;
  Eigen::Matrix<double, 6, 6> P_bb_;
  Mat15 sqrt_information_ = Mat15::Zero();
  Eigen::Matrix<double, 15, 6> whitened_bias_jacobian_ = Eigen::Matrix<double, 15, 6>::Zero();
  bool finalized_ = false;
};

// Linear interpolation of a sample at t_ns between two samples a.t_ns <= t_ns <= b.t_ns.
inline ImuSample InterpolateImuSample(const ImuSample& a, const ImuSample& b, int64_t t_ns) {
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  ImuSample out;
  out.t_ns = t_ns;
  out.acc = (1.0 - s) * a.acc + s * b.acc;
  out.gyr = (1.0 - s) * a.gyr + s * b.gyr;
  return out;
}

// Preintegrates the time-ordered samples over [t0_ns, t1_ns]: the boundary
// samples are interpolated at t0 and t1, every sample strictly inside is used.
// Returns a finalized preintegration. Throws std::invalid_argument if the
// timestamps do not increase strictly or do not cover the interval.
inline ImuPreintegration IntegrateImuInterval(const std::vector<ImuSample>& samples,
                                              int64_t t0_ns, int64_t t1_ns,
                                              const ImuNoiseParams& params,
                                              const Eigen::Vector3d& ba_lin,
                                              const Eigen::Vector3d& bg_lin) {
  if (!(t1_ns > t0_ns)) {
    std::ostringstream os;
    os << "IntegrateImuInterval: t1_ns (" << t1_ns << ") must be greater than t0_ns (" << t0_ns
       << ")";
    throw std::invalid_argument(os.str());
  }
  if (samples.size() < 2) {
    throw std::invalid_argument("IntegrateImuInterval: need at least 2 samples, got " +
                                std::to_string(samples.size()));
  }
  for (size_t k = 1; k < samples.size(); ++k) {
    if (!(samples[k].t_ns > samples[k - 1].t_ns)) {
      std::ostringstream os;
      os << "IntegrateImuInterval: samples[" << k << "].t_ns (" << samples[k].t_ns
         << ") is not greater than samples[" << k - 1 << "].t_ns (" << samples[k - 1].t_ns << ")";
      throw std::invalid_argument(os.str());
    }
  }
  if (samples.front().t_ns > t0_ns || samples.back().t_ns < t1_ns) {
    std::ostringstream os;
    os << "IntegrateImuInterval: samples cover t_ns [" << samples.front().t_ns << ", "
       << samples.back().t_ns << "] but the interval is [t0_ns " << t0_ns << ", t1_ns " << t1_ns
       << "]";
    throw std::invalid_argument(os.str());
  }
  // First sample with t > t0 (exists since back().t_ns >= t1_ns > t0_ns).
  size_t k = 1;
  while (samples[k].t_ns <= t0_ns) ++k;
  const ImuSample s0 = InterpolateImuSample(samples[k - 1], samples[k], t0_ns);
  ImuPreintegration pre(params, s0.acc, s0.gyr, ba_lin, bg_lin);
  int64_t t_prev = t0_ns;
  for (; k < samples.size() && samples[k].t_ns < t1_ns; ++k) {
    pre.Integrate(1e-9 * static_cast<double>(samples[k].t_ns - t_prev), samples[k].acc,
                  samples[k].gyr);
    t_prev = samples[k].t_ns;
  }
  // samples[k] is the first sample with t >= t1 (k >= 1 and samples[k-1].t_ns < t1_ns).
  const ImuSample s1 = InterpolateImuSample(samples[k - 1], samples[k], t1_ns);
  pre.Integrate(1e-9 * static_cast<double>(t1_ns - t_prev), s1.acc, s1.gyr);
  pre.Finalize();
  return pre;
}

}  // namespace mdevio
