// ImuPreintegration: closed-form motions, an analytic trajectory, the bias
// Jacobian, covariance against Monte Carlo, re-propagation and bad input.
#include "mdevio/factors/imu_preintegration.h"

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace mdevio {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;

// A smooth body trajectory with exact derivatives: R(t) = Exp(phi(t)), so the
// body rate is Jr(phi) phi_dot (so3.h: Exp(phi + d) = Exp(phi) Exp(Jr(phi) d)).
struct Trajectory {
  std::function<Eigen::Vector3d(double)> p, v, a, phi, phi_dot;

  Eigen::Quaterniond q(double t) const { return ExpQ(Eigen::Vector3d(phi(t))); }
  Eigen::Vector3d omega_b(double t) const { return RightJacobian(phi(t)) * phi_dot(t); }
  ImuState State(double t) const {
    ImuState s;
    s.p_w_b = p(t);
    s.q_w_b = q(t);
    s.v_w = v(t);
    return s;
  }
  // Noise-free sensor: specific force and body rate plus constant biases.
  ImuSample Sample(double t, int64_t t_ns, const Eigen::Vector3d& g, const Eigen::Vector3d& ba,
                   const Eigen::Vector3d& bg) const {
    ImuSample s;
    s.t_ns = t_ns;
    s.acc = q(t).conjugate() * (a(t) - g) + ba;
    s.gyr = omega_b(t) + bg;
    return s;
  }
};

Trajectory SinusoidTrajectory() {
  // Half a metre, a few rad/s^2 of angular acceleration: handheld-like.
  const Eigen::Vector3d A(0.5, 0.4, 0.2), w(2.0 * kPi * 0.5, 2.0 * kPi * 0.7, 2.0 * kPi * 0.9);
  const Eigen::Vector3d B(0.3, 0.25, 0.6), u(2.0 * kPi * 0.4, 2.0 * kPi * 0.6, 2.0 * kPi * 0.3);
  const Eigen::Vector3d c(0.1, -0.2, 0.3);
  Trajectory tr;
  tr.p = [=](double t) {
    return Eigen::Vector3d(A.x() * std::sin(w.x() * t), A.y() * std::cos(w.y() * t),
                           A.z() * std::sin(w.z() * t) + 0.3 * t);
  };
  tr.v = [=](double t) {
    return Eigen::Vector3d(A.x() * w.x() * std::cos(w.x() * t),
                           -A.y() * w.y() * std::sin(w.y() * t),
                           A.z() * w.z() * std::cos(w.z() * t) + 0.3);
  };
  tr.a = [=](double t) {
    return Eigen::Vector3d(-A.x() * w.x() * w.x() * std::sin(w.x() * t),
                           -A.y() * w.y() * w.y() * std::cos(w.y() * t),
                           -A.z() * w.z() * w.z() * std::sin(w.z() * t));
  };
  tr.phi = [=](double t) {
    return Eigen::Vector3d(c.x() + B.x() * std::sin(u.x() * t), c.y() + B.y() * std::sin(u.y() * t),
                           c.z() + B.z() * std::sin(u.z() * t));
  };
  tr.phi_dot = [=](double t) {
    return Eigen::Vector3d(B.x() * u.x() * std::cos(u.x() * t), B.y() * u.y() * std::cos(u.y() * t),
                           B.z() * u.z() * std::cos(u.z() * t));
  };
  return tr;
}

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return LogQ(Eigen::Quaterniond(a.conjugate() * b)).norm() * kRadToDeg;
}

template <typename E, typename F>
void ExpectThrowsWith(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one mentioning '" << needle << "'";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message '" << e.what() << "' does not mention '" << needle << "'";
  }
}

// Integrates samples at uniform dt with the first one as the start sample.
ImuPreintegration IntegrateAll(const std::vector<ImuSample>& s, const ImuNoiseParams& params,
                               const Eigen::Vector3d& ba, const Eigen::Vector3d& bg) {
  ImuPreintegration pre(params, s[0].acc, s[0].gyr, ba, bg);
  for (size_t k = 1; k < s.size(); ++k) {
    pre.Integrate(1e-9 * static_cast<double>(s[k].t_ns - s[k - 1].t_ns), s[k].acc, s[k].gyr);
  }
  return pre;
}

// Random IMU signal around hover: specific force near +g, rates up to ~1 rad/s.
std::vector<ImuSample> RandomSamples(std::mt19937& rng, int n, int64_t dt_ns) {
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<ImuSample> s(n);
  const Eigen::Vector3d a_mean(nd(rng), nd(rng), 9.81 + nd(rng));
  const Eigen::Vector3d w_mean(0.5 * nd(rng), 0.5 * nd(rng), 0.5 * nd(rng));
  for (int k = 0; k < n; ++k) {
    s[k].t_ns = k * dt_ns;
    s[k].acc = a_mean + 0.5 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    s[k].gyr = w_mean + 0.2 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
  }
  return s;
}

constexpr int64_t kDt200Hz = 5'000'000;  // ns

TEST(ImuPreintegration, ConstantAccelerationNoRotation) {
  const ImuNoiseParams params;
  const Eigen::Quaterniond q0 = ExpQ(Eigen::Vector3d(0.3, -0.2, 0.5));
  const Eigen::Vector3d a_w(0.7, -0.4, 1.1), v0(1.0, 0.5, -0.3), p0(2.0, -1.0, 0.5);
  const Eigen::Vector3d ba(0.05, -0.02, 0.1), bg(0.003, -0.001, 0.002);
  const Eigen::Vector3d f_b = q0.conjugate() * (a_w - params.gravity_w);
  std::vector<ImuSample> s(201);
  for (int k = 0; k <= 200; ++k) s[k] = ImuSample{k * kDt200Hz, f_b + ba, bg};
  const ImuPreintegration pre = IntegrateAll(s, params, ba, bg);
  const double T = 1.0;
  EXPECT_NEAR(pre.sum_dt(), T, 1e-12);
  // Midpoint integration is exact for constant acceleration: hold round-off only.
  EXPECT_LT((pre.delta_v() - f_b * T).norm(), 1e-10);
  EXPECT_LT((pre.delta_p() - 0.5 * f_b * T * T).norm(), 1e-10);
  EXPECT_LT(AngleDeg(pre.delta_q(), Eigen::Quaterniond::Identity()), 1e-10);

  ImuState s0;
  s0.p_w_b = p0;
  s0.q_w_b = q0;
  s0.v_w = v0;
  s0.ba = ba;
  s0.bg = bg;
  const ImuState s1 = pre.Predict(s0);
  EXPECT_LT((s1.p_w_b - (p0 + v0 * T + 0.5 * a_w * T * T)).norm(), 1e-9);
  EXPECT_LT((s1.v_w - (v0 + a_w * T)).norm(), 1e-9);
  EXPECT_LT(AngleDeg(s1.q_w_b, q0), 1e-9);
}

TEST(ImuPreintegration, ConstantRotationRateNoTranslation) {
  const ImuNoiseParams params;
  const Eigen::Quaterniond q0 = ExpQ(Eigen::Vector3d(-0.4, 0.1, 1.2));
  const Eigen::Vector3d w_b(0.6, -0.9, 1.4), p0(1.0, 2.0, 3.0);
  const Eigen::Vector3d ba(-0.03, 0.04, 0.02), bg(-0.002, 0.001, 0.004);
  std::vector<ImuSample> s(201);
  for (int k = 0; k <= 200; ++k) {
    const double t = 0.005 * k;
    const Eigen::Quaterniond q = q0 * ExpQ(Eigen::Vector3d(w_b * t));
    s[k] = ImuSample{k * kDt200Hz, q.conjugate() * (-params.gravity_w) + ba, w_b + bg};
  }
  const ImuPreintegration pre = IntegrateAll(s, params, ba, bg);
  // Constant rate: Exp is exact; midpoint of R·f = -g is exact too.
  EXPECT_LT(AngleDeg(pre.delta_q(), ExpQ(Eigen::Vector3d(w_b * 1.0))), 1e-9);
  ImuState s0;
  s0.p_w_b = p0;
  s0.q_w_b = q0;
  s0.ba = ba;
  s0.bg = bg;
  const ImuState s1 = pre.Predict(s0);
  EXPECT_LT((s1.p_w_b - p0).norm(), 1e-9);
  EXPECT_LT(s1.v_w.norm(), 1e-9);
  EXPECT_LT(AngleDeg(s1.q_w_b, q0 * ExpQ(Eigen::Vector3d(w_b * 1.0))), 1e-9);
}

TEST(ImuPreintegration, TrajectoryBodyRateMatchesFiniteDifference) {
  // Guards the test's own ground truth: omega_b = Jr(phi) phi_dot.
  const Trajectory tr = SinusoidTrajectory();
  for (double t : {0.1, 0.37, 0.8}) {
    const double h = 1e-5;
    const Eigen::Vector3d w_fd =
        LogQ(Eigen::Quaterniond(tr.q(t - h).conjugate() * tr.q(t + h))) / (2.0 * h);
    EXPECT_LT((w_fd - tr.omega_b(t)).norm(), 1e-7);
    EXPECT_LT(((tr.p(t + h) - tr.p(t - h)) / (2 * h) - tr.v(t)).norm(), 1e-7);
    EXPECT_LT(((tr.v(t + h) - tr.v(t - h)) / (2 * h) - tr.a(t)).norm(), 1e-7);
  }
}

// Noise-free dead reckoning of the analytic trajectory over 1 s at 200 Hz,
// through IntegrateImuInterval (uniform, and jittered with off-grid boundaries).
TEST(ImuPreintegration, AnalyticTrajectoryDeadReckoning) {
  const ImuNoiseParams params;
  const Trajectory tr = SinusoidTrajectory();
  const Eigen::Vector3d ba(0.08, -0.05, 0.12), bg(0.004, -0.003, 0.002);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-1.5e6, 1.5e6);  // ns, +-30% of 5 ms
  for (bool jittered : {false, true}) {
    std::vector<ImuSample> s;
    const int64_t t_start = 1'000'000'000;
    for (int k = -2; k <= 203; ++k) {
      int64_t t_ns = t_start + k * kDt200Hz;
      if (jittered) t_ns += static_cast<int64_t>(jitter(rng));
      s.push_back(tr.Sample(1e-9 * static_cast<double>(t_ns - t_start), t_ns, params.gravity_w,
                            ba, bg));
    }
    // Off-grid boundaries exercise the interpolated boundary samples.
    const int64_t t0 = t_start + (jittered ? 1'234'567 : 0);
    const int64_t t1 = t0 + 1'000'000'000;
    const ImuPreintegration pre = IntegrateImuInterval(s, t0, t1, params, ba, bg);
    const double t0_s = 1e-9 * static_cast<double>(t0 - t_start);
    const double t1_s = 1e-9 * static_cast<double>(t1 - t_start);
    EXPECT_NEAR(pre.sum_dt(), 1.0, 1e-12);
    ImuState si = tr.State(t0_s);
    si.ba = ba;
    si.bg = bg;
    const ImuState sj = pre.Predict(si);
    const double e_p = (sj.p_w_b - tr.p(t1_s)).norm();
    const double e_v = (sj.v_w - tr.v(t1_s)).norm();
    const double e_q = AngleDeg(sj.q_w_b, tr.q(t1_s));
    std::printf("[dead reckoning 1 s, %s] |dp| = %.3g m, |dv| = %.3g m/s, |dq| = %.3g deg\n",
                jittered ? "jittered dt" : "uniform dt", e_p, e_v, e_q);
    // Measured (uniform / jittered): 1.0e-4 / 1.2e-4 m, 7.2e-4 / 8.3e-4 deg, 4.8e-5 / 5.7e-5 m/s.
    EXPECT_LT(e_p, 1e-3);
    EXPECT_LT(e_q, 0.01);
    EXPECT_LT(e_v, 5e-3);
  }
}

// First-order bias correction against re-integration with shifted biases; the
// error must shrink quadratically (ratio ~4 when the shift halves).
TEST(ImuPreintegration, BiasJacobianFirstOrder) {
  std::mt19937 rng(11);
  const ImuNoiseParams params;
  const std::vector<ImuSample> s = RandomSamples(rng, 101, kDt200Hz);  // 0.5 s
  const Eigen::Vector3d ba0(0.1, -0.2, 0.05), bg0(0.01, 0.02, -0.01);
  const ImuPreintegration base = IntegrateAll(s, params, ba0, bg0);
  const Eigen::Vector3d da(0.3, -0.2, 0.25), dg(0.04, -0.03, 0.05);
  double prev[3] = {0, 0, 0};
  for (int i = 0; i < 4; ++i) {
    const double scale = std::pow(0.5, i);
    const Eigen::Vector3d ba = ba0 + scale * da, bg = bg0 + scale * dg;
    const ImuPreintegration fresh = IntegrateAll(s, params, ba, bg);
    const double e[3] = {
        (base.CorrectedDeltaP(ba, bg) - fresh.delta_p()).norm(),
        LogQ(Eigen::Quaterniond(base.CorrectedDeltaQ(bg).conjugate() * fresh.delta_q())).norm(),
        (base.CorrectedDeltaV(ba, bg) - fresh.delta_v()).norm()};
    const double change[3] = {
        (base.delta_p() - fresh.delta_p()).norm(),
        LogQ(Eigen::Quaterniond(base.delta_q().conjugate() * fresh.delta_q())).norm(),
        (base.delta_v() - fresh.delta_v()).norm()};
    for (int c = 0; c < 3; ++c) {
      // The correction removes all but a small second-order part of the change.
      EXPECT_LT(e[c], 0.05 * change[c]) << "component " << c << " scale " << scale;
      if (i > 0) {
        const double ratio = prev[c] / e[c];
        std::printf("[bias jacobian] component %d scale %.4g: error %.3g, ratio %.3f\n", c, scale,
                    e[c], ratio);
        // Measured 4.000-4.002; input signal seeds 1-30: 3.999-4.010.
        EXPECT_GT(ratio, 3.5) << "component " << c;
        EXPECT_LT(ratio, 4.5) << "component " << c;
      }
      prev[c] = e[c];
    }
  }
}

// The δθ_i column of the 15x15 Jacobian has a closed form: an initial rotation
// error δθ0 rotates the whole integration, γ' = Exp(δθ0) γ = γ Exp(γ^T δθ0),
// α' = Exp(δθ0) α, β' = Exp(δθ0) β. The δp_i and δv_i columns are [I 0 0] and [T·I 0 I].
TEST(ImuPreintegration, StateJacobianColumnsClosedForm) {
  std::mt19937 rng(12);
  const ImuNoiseParams params;
  const std::vector<ImuSample> s = RandomSamples(rng, 61, kDt200Hz);
  const ImuPreintegration pre = IntegrateAll(s, params, Eigen::Vector3d(0.1, 0.0, -0.1),
                                             Eigen::Vector3d(0.0, 0.01, 0.02));
  const Eigen::Matrix<double, 15, 15> J = pre.jacobian();
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  EXPECT_LT((J.block<3, 3>(kImuP, kImuR) + Skew(pre.delta_p())).norm(), 1e-12);
  EXPECT_LT((J.block<3, 3>(kImuR, kImuR) - pre.delta_q().toRotationMatrix().transpose()).norm(),
            1e-12);
  EXPECT_LT((J.block<3, 3>(kImuV, kImuR) + Skew(pre.delta_v())).norm(), 1e-12);
  EXPECT_LT((J.block<9, 3>(0, kImuP) - (Eigen::Matrix<double, 9, 3>() << I, 0 * I, 0 * I).finished())
                .norm(),
            1e-15);
  EXPECT_LT((J.block<9, 3>(0, kImuV) -
             (Eigen::Matrix<double, 9, 3>() << pre.sum_dt() * I, 0 * I, I).finished())
                .norm(),
            1e-12);
  EXPECT_LT((J.bottomLeftCorner<6, 9>()).norm(), 1e-15);
  EXPECT_LT((J.bottomRightCorner<6, 6>() - Eigen::Matrix<double, 6, 6>::Identity()).norm(),
            1e-15);
  EXPECT_LT((J.block<3, 3>(kImuR, kImuBa).norm()), 1e-15);  // rotation ignores ba
}

TEST(ImuPreintegration, SqrtInformationIsUpperCholeskyFactorOfInformation) {
  std::mt19937 rng(13);
  const std::vector<ImuSample> s = RandomSamples(rng, 41, kDt200Hz);
  ImuPreintegration pre = IntegrateAll(s, ImuNoiseParams(), Eigen::Vector3d::Zero(),
                                       Eigen::Vector3d::Zero());
  pre.Finalize();
  const Eigen::Matrix<double, 15, 15> U = pre.sqrt_information();
  const Eigen::Matrix<double, 15, 15> P = pre.covariance();
  EXPECT_EQ((U.triangularView<Eigen::StrictlyLower>().toDenseMatrix().cwiseAbs().maxCoeff()), 0.0);
  EXPECT_GT((U.diagonal().minCoeff()), 0.0);
  // Unique upper factor with U^T U = P^-1: equal to the textbook LLT(P^-1).matrixU().
  const Eigen::Matrix<double, 15, 15> U_ref = Eigen::LLT<Eigen::Matrix<double, 15, 15>>(
      P.inverse()).matrixU();
  EXPECT_LT((U - U_ref).cwiseAbs().maxCoeff(), 1e-6 * U_ref.cwiseAbs().maxCoeff());
  EXPECT_LT(((U.transpose() * U * P) - Eigen::Matrix<double, 15, 15>::Identity())
                .cwiseAbs()
                .maxCoeff(),
            1e-6);
}

TEST(ImuPreintegration, SingleStepCovarianceIsPositiveDefinite) {
  // One step (e.g. an interval shorter than the IMU period) must still finalize.
  const ImuNoiseParams params;
  std::vector<ImuSample> s = {ImuSample{0, Eigen::Vector3d(0.1, 0.2, 9.8), Eigen::Vector3d(0.1, 0, 0)},
                              ImuSample{kDt200Hz, Eigen::Vector3d(0.2, 0.1, 9.7),
                                        Eigen::Vector3d(0, 0.1, 0)}};
  const ImuPreintegration pre =
      IntegrateImuInterval(s, 1'000'000, 3'000'000, params, Eigen::Vector3d::Zero(),
                           Eigen::Vector3d::Zero());
  EXPECT_EQ(pre.num_samples(), 2);
  EXPECT_NEAR(pre.sum_dt(), 0.002, 1e-15);
  const Eigen::Matrix<double, 15, 15>& U = pre.sqrt_information();
  EXPECT_TRUE(U.allFinite());
  // U^T U P = I.
  const Eigen::Matrix<double, 15, 15> UtUP = U.transpose() * U * pre.covariance();
  EXPECT_LT((UtUP - Eigen::Matrix<double, 15, 15>::Identity()).cwiseAbs().maxCoeff(), 1e-6);
}

// Propagated covariance against 2000 noisy integrations of 0.2 s at 200 Hz
// with per-sample white noise (variance sigma^2/dt) and bias random walks.
TEST(ImuPreintegration, CovarianceMatchesMonteCarlo) {
  std::mt19937 rng(2024);
  ImuNoiseParams params;
  // Larger than EuRoC so that every block is far above round-off; the
  // bias walks are inflated so their coupling into p, θ, v is visible too.
  params.acc_n = 0.02;
  params.gyr_n = 0.002;
  params.acc_w = 0.05;
  params.gyr_w = 0.005;
  const double dt = 0.005;
  const int n = 41;
  const std::vector<ImuSample> nominal = RandomSamples(rng, n, kDt200Hz);
  const Eigen::Vector3d ba0(0.05, 0.02, -0.03), bg0(0.002, -0.004, 0.001);
  ImuPreintegration ref = IntegrateAll(nominal, params, ba0, bg0);  // noise-free deltas

  const int runs = 2000;
  std::normal_distribution<double> nd(0.0, 1.0);
  auto randn3 = [&]() { return Eigen::Vector3d(nd(rng), nd(rng), nd(rng)); };
  const double sa = params.acc_n / std::sqrt(dt), sg = params.gyr_n / std::sqrt(dt);
  const double swa = params.acc_w * std::sqrt(dt), swg = params.gyr_w * std::sqrt(dt);
  std::vector<Eigen::Matrix<double, 15, 1>> err(runs);
  Eigen::Matrix<double, 15, 1> mean = Eigen::Matrix<double, 15, 1>::Zero();
  for (int r = 0; r < runs; ++r) {
    Eigen::Vector3d ba = ba0, bg = bg0;  // true biases, drifting
    auto measure = [&](const ImuSample& s, Eigen::Vector3d* acc, Eigen::Vector3d* gyr) {
      *acc = s.acc + (ba - ba0) + sa * randn3();
      *gyr = s.gyr + (bg - bg0) + sg * randn3();
    };
    Eigen::Vector3d acc, gyr;
    measure(nominal[0], &acc, &gyr);
    ImuPreintegration pre(params, acc, gyr, ba0, bg0);
    for (int k = 1; k < n; ++k) {
      ba += swa * randn3();
      bg += swg * randn3();
      measure(nominal[k], &acc, &gyr);
      pre.Integrate(dt, acc, gyr);
    }
    Eigen::Matrix<double, 15, 1>& e = err[r];
    e.segment<3>(kImuP) = pre.delta_p() - ref.delta_p();
    e.segment<3>(kImuR) = LogQ(Eigen::Quaterniond(ref.delta_q().conjugate() * pre.delta_q()));
    e.segment<3>(kImuV) = pre.delta_v() - ref.delta_v();
    e.segment<3>(kImuBa) = ba - ba0;
    e.segment<3>(kImuBg) = bg - bg0;
    mean += e;
  }
  mean /= runs;
  Eigen::Matrix<double, 15, 15> C = Eigen::Matrix<double, 15, 15>::Zero();
  for (const auto& e : err) C += (e - mean) * (e - mean).transpose();
  C /= (runs - 1);
  const Eigen::Matrix<double, 15, 15> P = ref.covariance();
  // Each 3x3 diagonal block: the trace within 10% (sampling error of a trace of
  // 3 variances from 2000 runs is ~2%), and every diagonal entry within 15%.
  // Measured (seed 2024): traces within 2.1% (p), entries within 4.0% (bg z). Seeds 1-30:
  // worst 6.6% and 10.2% (1.5x margin to both); the sd of one entry's ratio is 3.2%.
  const char* names[5] = {"p", "theta", "v", "ba", "bg"};
  for (int b = 0; b < 5; ++b) {
    const double tr_mc = C.block<3, 3>(3 * b, 3 * b).trace();
    const double tr_model = P.block<3, 3>(3 * b, 3 * b).trace();
    std::printf("[covariance] block %-5s trace model %.4g, Monte Carlo %.4g, ratio %.4f\n",
                names[b], tr_model, tr_mc, tr_mc / tr_model);
    EXPECT_NEAR(tr_mc / tr_model, 1.0, 0.10) << names[b];
    for (int i = 0; i < 3; ++i) {
      const int k = 3 * b + i;
      EXPECT_NEAR(C(k, k) / P(k, k), 1.0, 0.15) << names[b] << " entry " << i;
    }
  }
}

TEST(ImuPreintegration, RepropagateMatchesFreshIntegration) {
  std::mt19937 rng(5);
  const ImuNoiseParams params;
  const std::vector<ImuSample> s = RandomSamples(rng, 61, kDt200Hz);
  const Eigen::Vector3d ba0(0.0, 0.0, 0.0), bg0(0.0, 0.0, 0.0);
  const Eigen::Vector3d ba1(0.2, -0.1, 0.3), bg1(0.02, 0.01, -0.03);
  ImuPreintegration pre = IntegrateAll(s, params, ba0, bg0);
  pre.Finalize();
  const Eigen::Vector3d dp_before = pre.delta_p();
  pre.Repropagate(ba1, bg1);
  ImuPreintegration fresh = IntegrateAll(s, params, ba1, bg1);
  fresh.Finalize();
  EXPECT_GT((dp_before - fresh.delta_p()).norm(), 1e-3);  // the biases matter here
  EXPECT_TRUE(pre.finalized());
  EXPECT_EQ(pre.ba_lin(), ba1);
  EXPECT_EQ(pre.bg_lin(), bg1);
  EXPECT_NEAR(pre.sum_dt(), fresh.sum_dt(), 1e-15);
  EXPECT_LT((pre.delta_p() - fresh.delta_p()).norm(), 1e-14);
  EXPECT_LT((pre.delta_v() - fresh.delta_v()).norm(), 1e-14);
  EXPECT_LT(AngleDeg(pre.delta_q(), fresh.delta_q()), 1e-12);
  EXPECT_LT((pre.jacobian() - fresh.jacobian()).cwiseAbs().maxCoeff(), 1e-14);
  EXPECT_LT((pre.covariance() - fresh.covariance()).cwiseAbs().maxCoeff(),
            1e-12 * fresh.covariance().cwiseAbs().maxCoeff());
  EXPECT_LT((pre.sqrt_information() - fresh.sqrt_information()).cwiseAbs().maxCoeff(),
            1e-9 * fresh.sqrt_information().cwiseAbs().maxCoeff());
}

TEST(ImuPreintegration, NeedsRepropagationRespectsThresholds) {
  ImuNoiseParams params;
  params.repropagate_ba_threshold = 0.2;
  params.repropagate_bg_threshold = 0.02;
  const Eigen::Vector3d ba0(0.1, 0.0, -0.1), bg0(0.0, 0.01, 0.0);
  const ImuPreintegration pre(params, Eigen::Vector3d(0, 0, 9.81), Eigen::Vector3d::Zero(), ba0,
                              bg0);
  const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -2.0, 2.0).normalized();
  EXPECT_FALSE(pre.NeedsRepropagation(ba0, bg0));
  EXPECT_FALSE(pre.NeedsRepropagation(ba0 + 0.19 * dir, bg0));
  EXPECT_TRUE(pre.NeedsRepropagation(ba0 + 0.21 * dir, bg0));
  EXPECT_FALSE(pre.NeedsRepropagation(ba0, bg0 + 0.019 * dir));
  EXPECT_TRUE(pre.NeedsRepropagation(ba0, bg0 + 0.021 * dir));
  EXPECT_FALSE(pre.NeedsRepropagation(ba0 + 0.19 * dir, bg0 + 0.019 * dir));
}

TEST(ImuPreintegration, RejectsBadSamples) {
  const ImuNoiseParams params;
  const Eigen::Vector3d a(0, 0, 9.81), w(0.1, 0, 0), z = Eigen::Vector3d::Zero();
  ImuPreintegration pre(params, a, w, z, z);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ExpectThrowsWith<std::invalid_argument>([&] { pre.Integrate(0.0, a, w); }, "dt");
  ExpectThrowsWith<std::invalid_argument>([&] { pre.Integrate(-0.005, a, w); }, "dt");
  ExpectThrowsWith<std::invalid_argument>([&] { pre.Integrate(nan, a, w); }, "dt");
  ExpectThrowsWith<std::invalid_argument>(
      [&] { pre.Integrate(0.005, Eigen::Vector3d(nan, 0, 0), w); }, "acc");
  ExpectThrowsWith<std::invalid_argument>(
      [&] { pre.Integrate(0.005, a, Eigen::Vector3d(0, inf, 0)); }, "gyr");
  ExpectThrowsWith<std::invalid_argument>(
      [&] { ImuPreintegration tmp(params, Eigen::Vector3d(nan, 0, 0), w, z, z); }, "acc0");
  ExpectThrowsWith<std::invalid_argument>(
      [&] { ImuPreintegration tmp(params, a, w, z, Eigen::Vector3d(0, 0, nan)); }, "bg_lin");
  // Rejected samples leave the state untouched.
  EXPECT_EQ(pre.num_samples(), 1);
  EXPECT_EQ(pre.sum_dt(), 0.0);
  ExpectThrowsWith<std::logic_error>([&] { (void)pre.sqrt_information(); }, "Finalize");
  ExpectThrowsWith<std::logic_error>([&] { pre.Finalize(); }, "no samples");
}

TEST(ImuPreintegration, RejectsBadIntervals) {
  const ImuNoiseParams params;
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  std::vector<ImuSample> s;
  for (int k = 0; k < 10; ++k) s.push_back(ImuSample{k * kDt200Hz, Eigen::Vector3d(0, 0, 9.81), z});
  // Uncovered at either end.
  ExpectThrowsWith<std::invalid_argument>(
      [&] { IntegrateImuInterval(s, -1, 20'000'000, params, z, z); }, "t0_ns");
  ExpectThrowsWith<std::invalid_argument>(
      [&] { IntegrateImuInterval(s, 0, 45'000'001, params, z, z); }, "t1_ns");
  ExpectThrowsWith<std::invalid_argument>(
      [&] { IntegrateImuInterval(s, 20'000'000, 20'000'000, params, z, z); }, "t1_ns");
  ExpectThrowsWith<std::invalid_argument>(
      [&] { IntegrateImuInterval({s[0]}, 0, 1, params, z, z); }, "samples");
  auto bad = s;
  bad[4].t_ns = bad[3].t_ns;  // not strictly increasing
  ExpectThrowsWith<std::invalid_argument>(
      [&] { IntegrateImuInterval(bad, 0, 40'000'000, params, z, z); }, "samples[4].t_ns");
  // The exact cover is accepted, and the boundaries are interpolated.
  const ImuPreintegration whole = IntegrateImuInterval(s, 0, 45'000'000, params, z, z);
  EXPECT_NEAR(whole.sum_dt(), 0.045, 1e-15);
  EXPECT_EQ(whole.num_samples(), 10);
  const ImuPreintegration inner = IntegrateImuInterval(s, 2'500'000, 12'500'000, params, z, z);
  EXPECT_NEAR(inner.sum_dt(), 0.010, 1e-15);
  EXPECT_EQ(inner.num_samples(), 4);  // 2.5 ms, 5 ms, 10 ms, 12.5 ms
  EXPECT_TRUE(inner.finalized());
}

TEST(ImuPreintegration, RejectsBadParams) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  struct Case {
    const char* field;
    std::function<void(ImuNoiseParams&, double)> set;
  };
  const std::vector<Case> cases = {
      {"acc_n", [](ImuNoiseParams& p, double x) { p.acc_n = x; }},
      {"gyr_n", [](ImuNoiseParams& p, double x) { p.gyr_n = x; }},
      {"acc_w", [](ImuNoiseParams& p, double x) { p.acc_w = x; }},
      {"gyr_w", [](ImuNoiseParams& p, double x) { p.gyr_w = x; }},
      {"repropagate_ba_threshold",
       [](ImuNoiseParams& p, double x) { p.repropagate_ba_threshold = x; }},
      {"repropagate_bg_threshold",
       [](ImuNoiseParams& p, double x) { p.repropagate_bg_threshold = x; }},
      {"gravity_w", [](ImuNoiseParams& p, double x) { p.gravity_w.z() = x; }},
  };
  EXPECT_NO_THROW(ImuNoiseParams().Validate());
  for (const Case& c : cases) {
    for (double bad : {0.0, -1.0, nan}) {
      if (std::string(c.field) == "gravity_w" && !std::isnan(bad)) continue;  // any finite g is fine
      ImuNoiseParams p;
      c.set(p, bad);
      ExpectThrowsWith<std::invalid_argument>([&] { p.Validate(); }, c.field);
      ExpectThrowsWith<std::invalid_argument>(
          [&] { ImuPreintegration tmp(p, Eigen::Vector3d(0, 0, 9.81), z, z, z); }, c.field);
    }
  }
}

}  // namespace
}  // namespace mdevio
