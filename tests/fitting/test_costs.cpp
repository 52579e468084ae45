// The fit's hand-made cost functions (fitting/src/costs.hpp) against plain Ceres automatic
// differentiation of the templated model: same residuals and Jacobians to round-off.
#include <gtest/gtest.h>

#include <random>

#include "../../fitting/src/costs.hpp"
#include "../../fitting/src/schur_covariance.hpp"
#include "synth.hpp"

namespace {
using namespace koi::fit::detail;

// Parameters around the paper's cases, with a1 shape and bend switched on, and frame times that
// cover before the onset, both ramps, the plateau and after the burst.
std::vector<std::array<double, kNumParams>> parameter_sets() {
  std::vector<std::array<double, kNumParams>> out;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 6; ++k) {
    std::array<double, kNumParams> p{};
    p[kA] = 0.1 + 0.03 * u(rng);
    p[kLambda] = 0.9 + 0.3 * u(rng);
    p[kT] = 0.3 + 0.05 * u(rng);
    p[kPhi0] = 3.0 * u(rng);
    p[kAlpha] = k % 2 ? 0.0 : 0.4 + 0.3 * u(rng);
    p[kOnset] = 0.05 + 0.01 * u(rng);
    p[kBurst] = 1.2 + 0.3 * u(rng);
    p[kRamp] = 0.5 + 0.3 * u(rng);
    p[kB1] = 0.02 * u(rng);
    p[kB2] = 0.03 * u(rng);
    p[kX0] = 0.3 + 0.12 * u(rng);
    p[kScale] = 1.0 + 0.03 * u(rng);
    out.push_back(p);
  }
  return out;
}

FramePoints frame_at(double t_s, bool skip_one) {
  FramePoints f;
  f.t_s = t_s;
  for (int i = 0; i <= 20; ++i) {
    if (skip_one && i == 9) continue;  // a missing station: a gap of two panels
    f.X.push_back(i / 20.0);
    f.d.push_back(0.01 * std::sin(i + 10 * t_s));
    f.w.push_back(koi::Vec2(0.3 - i / 20.0, 0.02 * std::cos(i + 7 * t_s)));
    f.station.push_back(i);
    f.weight.push_back(i == 20 ? 0.5 : 1.0);
  }
  return f;
}

void expect_same(ceres::CostFunction& mine, ceres::CostFunction& autodiff, std::vector<double*> blocks, bool exact,
                 const std::string& what) {
  const int m = mine.num_residuals();
  ASSERT_EQ(m, autodiff.num_residuals());
  const auto& sizes = mine.parameter_block_sizes();
  std::vector<std::vector<double>> j_mine, j_auto;
  std::vector<double*> pm, pa;
  for (int s : sizes) j_mine.emplace_back(m * s), j_auto.emplace_back(m * s);
  for (std::size_t b = 0; b < sizes.size(); ++b) pm.push_back(j_mine[b].data()), pa.push_back(j_auto[b].data());
  std::vector<double> r_mine(m), r_auto(m), r_plain(m);
  ASSERT_TRUE(mine.Evaluate(blocks.data(), r_mine.data(), pm.data()));
  ASSERT_TRUE(autodiff.Evaluate(blocks.data(), r_auto.data(), pa.data()));
  ASSERT_TRUE(mine.Evaluate(blocks.data(), r_plain.data(), nullptr));
  // Ceres' Jets divide by multiplying with the inverse: their values may differ from the plain
  // double evaluation in the last bits. The head-frame closed form gives the double evaluation's
  // residuals exactly (`exact`).
  for (int i = 0; i < m; ++i) {
    EXPECT_NEAR(r_mine[i], r_auto[i], 1e-14 * (1.0 + std::abs(r_auto[i]))) << what << " residual " << i;
    EXPECT_NEAR(r_mine[i], r_plain[i], 1e-14 * (1.0 + std::abs(r_auto[i]))) << what << " residual " << i;
    if (exact) {
      EXPECT_EQ(r_mine[i], r_plain[i]) << what << " residual " << i;
    }
  }
  for (std::size_t b = 0; b < sizes.size(); ++b)
    for (int i = 0; i < m * sizes[b]; ++i)
      EXPECT_NEAR(j_mine[b][i], j_auto[b][i], 1e-11 * (1.0 + std::abs(j_auto[b][i])))
          << what << " block " << b << " residual " << i / sizes[b] << " parameter " << i % sizes[b];
}

TEST(FittingCosts, HeadCostJacobianInClosedFormMatchesAutoDiff) {
  for (bool cruise : {false, true})
    for (auto p : parameter_sets())
      for (double tT = -0.4; tT < 2.2; tT += 0.09) {
        FramePoints f = frame_at(p[kOnset] + tT * p[kT], tT > 1.0);
        HeadCostFunction mine(&f, cruise);
        ceres::AutoDiffCostFunction<HeadCost, ceres::DYNAMIC, kNumParams> autodiff(
            new HeadCost{&f, cruise}, static_cast<int>(f.X.size()));
        expect_same(mine, autodiff, {p.data()}, true, "tT=" + std::to_string(tT) + (cruise ? " cruise" : ""));
      }
}

TEST(FittingCosts, HeadCostOnTheFreeParametersIsTheWholeVectorsColumns) {
  const std::vector<int> free = {kA, kLambda, kT, kPhi0, kOnset, kBurst, kRamp, kX0};  // held: α, b1, b2, scale
  for (auto p : parameter_sets())
    for (double tT = -0.4; tT < 2.2; tT += 0.21) {
      FramePoints f = frame_at(p[kOnset] + tT * p[kT], false);
      HeadCostFunction whole(&f, false), part(&f, false, p.data(), free);
      ASSERT_EQ(part.parameter_block_sizes(), std::vector<int32_t>{static_cast<int32_t>(free.size())});
      std::vector<double> q;
      for (int i : free) q.push_back(p[i]);
      const int m = whole.num_residuals(), nf = static_cast<int>(free.size());
      std::vector<double> r_w(m), r_p(m), j_w(m * kNumParams), j_p(m * nf);
      const double* pw[] = {p.data()};
      const double* pp[] = {q.data()};
      double* jw[] = {j_w.data()};
      double* jp[] = {j_p.data()};
      ASSERT_TRUE(whole.Evaluate(pw, r_w.data(), jw));
      ASSERT_TRUE(part.Evaluate(pp, r_p.data(), jp));
      for (int i = 0; i < m; ++i) {
        EXPECT_EQ(r_w[i], r_p[i]);
        for (int j = 0; j < nf; ++j) EXPECT_EQ(j_w[kNumParams * i + free[j]], j_p[nf * i + j]);
      }
    }
}

TEST(FittingCosts, WorldCostJacobianInClosedFormMatchesAutoDiff) {
  for (koi::fit::Loss loss : {koi::fit::Loss::none, koi::fit::Loss::huber, koi::fit::Loss::cauchy})
    for (bool cruise : {false, true})
      for (auto p : parameter_sets())
        for (double tT = -0.4; tT < 2.2; tT += 0.13) {
          FramePoints f = frame_at(p[kOnset] + tT * p[kT], tT > 1.0);
          double pose[3] = {0.01, -0.02, 0.3 + tT};
          WorldCost c{&f, cruise, loss, 0.02};
          WorldCostFunction mine(c);
          ceres::AutoDiffCostFunction<WorldCost, ceres::DYNAMIC, kNumParams, 3> autodiff(
              new WorldCost(c), 2 * static_cast<int>(f.X.size()));
          expect_same(mine, autodiff, {p.data(), pose}, false, "tT=" + std::to_string(tT) + (cruise ? " cruise" : ""));
        }
}

// Stations that do not start at the snout and a long gap (several panels, one split at X0).
TEST(FittingCosts, WorldCostJacobianWithGapsAndMissingSnout) {
  for (auto p : parameter_sets()) {
    FramePoints f;
    f.t_s = p[kOnset] + 0.6 * p[kT];
    for (double X : {0.1, 0.15, 0.45, 0.5, 0.55, 0.8, 1.0}) {
      f.X.push_back(X);
      f.w.push_back(koi::Vec2(0.3 - X, 0.01 * X));
      f.station.push_back(static_cast<int>(f.X.size()) - 1);
      f.weight.push_back(1.0);
      f.d.push_back(0.0);
    }
    double pose[3] = {0.01, -0.02, 0.3};
    WorldCost c{&f, false, koi::fit::Loss::none, 0.0};
    WorldCostFunction mine(c);
    ceres::AutoDiffCostFunction<WorldCost, ceres::DYNAMIC, kNumParams, 3> autodiff(new WorldCost(c), 2 * static_cast<int>(f.X.size()));
    expect_same(mine, autodiff, {p.data(), pose}, false, "gaps");
  }
}

}  // namespace

// The fit's covariance eliminates the per-frame placements one block at a time
// (fitting/src/schur_covariance.cpp). Checked against ceres::Covariance's DENSE_SVD, which
// factors the whole Jacobian, on a problem of the same shape: four global parameters (one held
// fixed by a SubsetManifold, as the fit's fixed parameters are) and three per frame, with
// residuals nonlinear in both.
namespace {
struct FrameResidual {
  double x0;
  bool uses_third;  // false: the frame's third parameter enters no residual (rank deficient)
  template <typename T>
  bool operator()(const T* g, const T* q, T* r) const {
    for (int j = 0; j < 6; ++j) {
      const double x = x0 + 0.3 * j;
      r[j] = sin(g[0] * x) + g[1] * x * x + g[2] * cos(q[0] + x) + g[3] * x * x * x + q[1] * x * g[1] - 0.2 * x;
      if (uses_third) r[j] += exp(0.1 * q[2] * x) * g[0];
    }
    return true;
  }
};

struct CovarianceProblem {
  std::array<double, 4> g{0.7, -0.3, 1.1, 0.5};
  std::vector<std::array<double, 3>> q;
  ceres::Problem pb;
  CovarianceProblem(int frames, bool deficient_frame) {
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> u(-1, 1);
    q.resize(frames);
    for (int k = 0; k < frames; ++k) {
      q[k] = {u(rng), u(rng), u(rng)};
      const bool uses_third = !(deficient_frame && k == frames / 2);
      pb.AddResidualBlock(new ceres::AutoDiffCostFunction<FrameResidual, 6, 4, 3>(new FrameResidual{0.1 * k, uses_third}),
                          nullptr, g.data(), q[k].data());
    }
    pb.SetManifold(g.data(), new ceres::SubsetManifold(4, {2}));
  }
  std::vector<double*> locals() {
    std::vector<double*> v;
    for (auto& b : q) v.push_back(b.data());
    return v;
  }
};
}  // namespace

// ceres::Covariance's DENSE_SVD of the whole Jacobian, the global block; false where it refuses.
static bool dense_svd_covariance(CovarianceProblem& p, double rcond, Eigen::Matrix<double, 4, 4, Eigen::RowMajor>& out) {
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.min_reciprocal_condition_number = rcond;
  ceres::Covariance ceres_cov(co);
  if (!ceres_cov.Compute(std::vector<std::pair<const double*, const double*>>{{p.g.data(), p.g.data()}}, &p.pb)) return false;
  ceres_cov.GetCovarianceBlock(p.g.data(), p.g.data(), out.data());
  return true;
}

TEST(FitCovariance, SchurEliminationMatchesCeresDenseSvd) {
  CovarianceProblem p(40, false);
  const double rcond = 1e-24;
  Eigen::MatrixXd schur;
  ASSERT_TRUE(koi::fit::detail::schur_covariance(p.pb, p.g.data(), p.locals(), rcond, schur));
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> dense;
  ASSERT_TRUE(dense_svd_covariance(p, rcond, dense));
  EXPECT_GT(dense.norm(), 0.0);
  EXPECT_LT((schur - dense).norm(), 1e-9 * dense.norm()) << "Schur:\n" << schur << "\nDENSE_SVD:\n" << dense;
  EXPECT_EQ(schur.row(2).norm(), 0.0);  // the fixed parameter has no variance
}

TEST(FitCovariance, RankDeficientPlacementIsRefusedAsCeresRefusesIt) {
  CovarianceProblem p(40, true);
  const double rcond = 1e-24;
  Eigen::MatrixXd schur;
  EXPECT_FALSE(koi::fit::detail::schur_covariance(p.pb, p.g.data(), p.locals(), rcond, schur));
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> dense;
  EXPECT_FALSE(dense_svd_covariance(p, rcond, dense));
}
