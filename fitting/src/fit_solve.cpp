// The Ceres solves of fit_recording (fit_phases.hpp), in the order it runs them: the multi-start
// on the cheap head-frame problem, the joint world fit with its retries, the end stations'
// reweighting, the robust pass and the covariance.
#include <algorithm>
#include <cmath>
#include <limits>

#include "fit_phases.hpp"
#include "schur_covariance.hpp"

namespace koi::fit::detail {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void apply_bounds(ceres::Problem& pb, double* p, const Setup& s) {
  for (int i = 0; i < kNumParams; ++i) {
    if (s.is_fixed(i)) continue;
    p[i] = std::clamp(p[i], s.lo[i], s.hi[i]);
    if (std::isfinite(s.lo[i])) pb.SetParameterLowerBound(p, i, s.lo[i]);
    if (std::isfinite(s.hi[i])) pb.SetParameterUpperBound(p, i, s.hi[i]);
  }
}

// The joint problem of every frame's world points, with the loss `loss` of scale k, solved from
// f.p and f.poses into pb and sum. The placements are eliminated first (DENSE_SCHUR): a dozen
// global parameters against three per frame.
void solve(Bout& b, const Setup& s, const FitOptions& opt, Loss loss, double k, JointFit& f, ceres::Problem& pb,
           ceres::Solver::Summary& sum) {
  for (std::size_t i = 0; i < b.frames.size(); ++i) {
    pb.AddResidualBlock(new WorldCostFunction(WorldCost{&b.frames[i], b.cruise, loss, k}), nullptr, f.p.data(),
                        f.poses[i].data());
  }
  if (!s.fixed.empty()) pb.SetManifold(f.p.data(), new ceres::SubsetManifold(kNumParams, s.fixed));
  apply_bounds(pb, f.p.data(), s);
  ceres::Solver::Options so;
  so.max_num_iterations = opt.max_iterations;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.num_threads = 1;
  so.function_tolerance = 1e-8;
  so.parameter_tolerance = 1e-8;
  auto* order = new ceres::ParameterBlockOrdering;
  for (auto& q : f.poses) order->AddElementToGroup(q.data(), 0);
  order->AddElementToGroup(f.p.data(), 1);
  so.linear_solver_ordering.reset(order);
  ceres::Solve(so, &pb, &sum);
}

// Each frame's placement as the data's head frame shows it.
void reset_poses(const Bout& b, JointFit& f) {
  f.poses.resize(b.frames.size());
  for (std::size_t i = 0; i < b.frames.size(); ++i) f.poses[i] = {b.pose_xy[i].x(), b.pose_xy[i].y(), b.pose_heading[i]};
}

bool converged(const ceres::Solver::Summary& s) {
  return s.termination_type == ceres::CONVERGENCE || s.termination_type == ceres::USER_SUCCESS;
}

}  // namespace

bool Setup::is_fixed(int i) const { return std::find(fixed.begin(), fixed.end(), i) != fixed.end(); }
bool Setup::free_on_lower(const Params& p, int i) const {
  return !is_fixed(i) && i != kAlpha && std::abs(p[i] - lo[i]) < 1e-6 * (1 + std::abs(lo[i]));
}
bool Setup::free_on_upper(const Params& p, int i) const {
  return !is_fixed(i) && i != kAlpha && std::abs(p[i] - hi[i]) < 1e-6 * (1 + std::abs(hi[i]));
}
bool Setup::on_bound(const Params& p) const {
  for (int i = 0; i < kNumParams; ++i)
    if (free_on_lower(p, i) || free_on_upper(p, i)) return true;
  return false;
}

double JointFit::fit_sigma(const ceres::Solver::Summary& s, const Bout& b, const Setup& setup) const {
  return std::sqrt(2.0 * s.final_cost / (b.n_res - setup.n_free));
}

double data_noise(const std::vector<FramePoints>& frames) {
  std::vector<double> e;
  for (std::size_t f = 1; f + 1 < frames.size(); ++f)
    if (frames[f - 1].X == frames[f].X && frames[f + 1].X == frames[f].X)
      for (std::size_t i = 0; i < frames[f].X.size(); ++i) {
        Vec2 d2 = frames[f + 1].w[i] - 2 * frames[f].w[i] + frames[f - 1].w[i];
        e.push_back(std::abs(d2.x()));
        e.push_back(std::abs(d2.y()));
      }
  if (e.size() <= 20) return std::numeric_limits<double>::infinity();
  std::nth_element(e.begin(), e.begin() + e.size() / 2, e.end());
  return e[e.size() / 2] / 0.6745 / std::sqrt(6.0);
}

// Every start is fitted on head-frame offsets of every k-th frame (at most about 60): the world
// fit's placements are what make it costly, and a start's rank needs only the wave.
RankedStarts rank_starts(const Bout& b, const Setup& s, const std::vector<Params>& starts, const FitOptions& opt,
                         FitResult& res) {
  const std::size_t stride = std::max<std::size_t>(1, b.frames.size() / 60);
  double best_cost = std::numeric_limits<double>::infinity();
  RankedStarts out;
  out.best = starts.front();
  int tried = 0;
  // The head-frame offsets do not depend on the length scale.
  std::vector<int> free_red;
  for (int i = 0; i < kNumParams; ++i)
    if (i != kScale && !s.is_fixed(i)) free_red.push_back(i);
  for (std::size_t si = 0; si < starts.size() && tried < std::max(1, opt.starts); ++si) {
    auto p = starts[si];
    // Only the free parameters are a parameter block (q); the held ones stay in p.
    std::vector<double> q;
    for (int i : free_red) q.push_back(p[i] = std::clamp(p[i], s.lo[i], s.hi[i]));
    ceres::Problem pb;
    for (std::size_t f = 0; f < b.frames.size(); f += stride)
      pb.AddResidualBlock(new HeadCostFunction(&b.frames[f], b.cruise, p.data(), free_red), nullptr, q.data());
    for (std::size_t j = 0; j < free_red.size(); ++j) {
      if (std::isfinite(s.lo[free_red[j]])) pb.SetParameterLowerBound(q.data(), static_cast<int>(j), s.lo[free_red[j]]);
      if (std::isfinite(s.hi[free_red[j]])) pb.SetParameterUpperBound(q.data(), static_cast<int>(j), s.hi[free_red[j]]);
    }
    ceres::Solver::Options so;
    so.max_num_iterations = 40;
    so.linear_solver_type = ceres::DENSE_QR;
    so.num_threads = 1;
    ceres::Solver::Summary sum;
    ceres::Solve(so, &pb, &sum);
    for (std::size_t j = 0; j < free_red.size(); ++j) p[free_red[j]] = q[j];
    ++tried;
    out.ranked.emplace_back(sum.final_cost, p);
    if (sum.final_cost < best_cost) best_cost = sum.final_cost, out.best = p, res.start_used = static_cast<int>(si);
  }
  std::sort(out.ranked.begin(), out.ranked.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  return out;
}

// A free parameter on its bound usually means a local minimum (e.g. a vanishing ramp), and so
// does a residual clearly above the noise the data show by themselves: then the runner-up starts
// (up to three) are fitted too and the lowest cost is kept.
void joint_fit(Bout& b, const Setup& s, const RankedStarts& starts, double sigma_data, const FitOptions& opt, JointFit& f,
               FitResult& res) {
  const auto& ranked = starts.ranked;
  f.p = starts.best;
  reset_poses(b, f);
  f.pb = std::make_unique<ceres::Problem>();
  solve(b, s, opt, Loss::none, 0.0, f, *f.pb, f.sum);
  res.iterations = static_cast<int>(f.sum.iterations.size());
  auto suspicious = [&](const ceres::Solver::Summary& sum) {
    return s.on_bound(f.p) || f.fit_sigma(sum, b, s) > 1.15 * sigma_data + 1e-4;
  };
  for (std::size_t alt = 1; alt < std::min<std::size_t>(ranked.size(), 4) && suspicious(f.sum); ++alt) {
    auto saved_p = f.p;
    auto saved_poses = f.poses;
    ceres::Solver::Summary sum_b;
    auto pb_b = std::make_unique<ceres::Problem>();
    f.p = ranked[alt].second;
    reset_poses(b, f);
    solve(b, s, opt, Loss::none, 0.0, f, *pb_b, sum_b);
    res.iterations += static_cast<int>(sum_b.iterations.size());
    if (sum_b.final_cost < f.sum.final_cost) {
      // Both problems point at the same parameter arrays; keep the better one's values.
      f.pb = std::move(pb_b);
      f.sum = sum_b;
      res.start_used = -static_cast<int>(alt);
    } else {
      f.p = saved_p;
      f.poses = saved_poses;
    }
  }
}

std::vector<double> world_residuals(const Bout& b, const JointFit& f, bool weighted) {
  std::vector<double> out;
  for (std::size_t i = 0; i < b.frames.size(); ++i) {
    const FramePoints& fr = b.frames[i];
    const auto& pose = f.poses[i];
    double hx[64], hy[64];
    head_frame_points(f.p.data(), fr.X.data(), static_cast<int>(fr.X.size()), fr.t_s, b.cruise, hx, hy);
    double c = f.p[kScale] * std::cos(pose[2]), s = f.p[kScale] * std::sin(pose[2]);
    for (std::size_t j = 0; j < fr.X.size(); ++j) {
      const double wt = weighted ? fr.weight[j] : 1.0;
      out.push_back(wt * (pose[0] + c * hx[j] - s * hy[j] - fr.w[j].x()));
      out.push_back(wt * (pose[1] + s * hx[j] + c * hy[j] - fr.w[j].y()));
    }
  }
  return out;
}

// Noise differs along the body: a tracker's end points (a tail tip extrapolated through a fin,
// a blurred snout) are less accurate than its interior ones, and an unweighted fit lets a few
// biased end points pull A_max and λ (the closed loop's tracked MT tail tip overshot the true
// one by 4 % of its excursion, which put A_max 1.6 % high; docs/fitting.md). When an end
// station's RMS residual is more than 3× the median station's, each end station noisier than
// the median gets the weight median / its RMS and the fit is redone: weighted least squares
// with the ends' noise estimated from the residuals.
void reweight_end_stations(Bout& b, const Setup& s, const Midlines& m, const FitOptions& opt, JointFit& f,
                           FitResult& res) {
  const std::size_t n_st = m.X_L.size();
  std::vector<double> weight(n_st, 1.0);
  // Iterated: the first, unweighted fit is itself pulled by the noisy ends, which hides part
  // of their misfit; up to three passes settle the weights.
  for (int pass = 0; pass < 3; ++pass) {
    const std::vector<double> r = world_residuals(b, f, false);
    std::vector<double> ss(n_st, 0.0), cnt(n_st, 0.0);
    std::size_t q = 0;
    for (const auto& fr : b.frames)
      for (std::size_t i = 0; i < fr.X.size(); ++i, q += 2)
        ss[fr.station[i]] += r[q] * r[q] + r[q + 1] * r[q + 1], cnt[fr.station[i]] += 1;
    std::vector<double> rms(n_st, kNaN), have;
    for (std::size_t i = 0; i < n_st; ++i)
      if (cnt[i] >= 4) rms[i] = std::sqrt(ss[i] / cnt[i]), have.push_back(rms[i]);
    if (have.size() < 5) break;
    std::nth_element(have.begin(), have.begin() + have.size() / 2, have.end());
    const double med = have[have.size() / 2];
    // Only the two ends, which the tracker extrapolates, are reweighted: a misfit spread over
    // the interior means the model has not found the data yet, and down-weighting it would
    // let the fit run away from the data (seen on noisy synthetic MT bouts).
    auto is_end = [&](std::size_t i) { return i == 0 || i + 1 == n_st; };
    bool uneven = false;
    for (std::size_t i = 0; i < n_st; ++i) uneven = uneven || (is_end(i) && std::isfinite(rms[i]) && rms[i] > 3.0 * med);
    if (!(med > 0) || (pass == 0 && !uneven)) break;
    double change = 0.0;
    for (std::size_t i = 0; i < n_st; ++i) {
      const double w = is_end(i) && std::isfinite(rms[i]) && rms[i] > med ? med / rms[i] : 1.0;
      change = std::max(change, std::abs(w - weight[i]));
      weight[i] = w;
    }
    if (change < 0.05) break;
    // Kept to fall back on: a reweighted fit that does not converge is not an improvement.
    const auto saved_p = f.p;
    const auto saved_poses = f.poses;
    const auto saved_sum = f.sum;
    auto saved_pb = std::move(f.pb);
    std::vector<std::vector<double>> saved_w;
    for (auto& fr : b.frames) {
      saved_w.push_back(fr.weight);
      for (std::size_t i = 0; i < fr.X.size(); ++i) fr.weight[i] = weight[fr.station[i]];
    }
    f.pb = std::make_unique<ceres::Problem>();
    solve(b, s, opt, Loss::none, 0.0, f, *f.pb, f.sum);
    res.iterations += static_cast<int>(f.sum.iterations.size());
    if (!converged(f.sum)) {
      f.p = saved_p, f.poses = saved_poses, f.sum = saved_sum, f.pb = std::move(saved_pb);
      for (std::size_t i = 0; i < b.frames.size(); ++i) b.frames[i].weight = saved_w[i];
      // The weights in force are those of the kept fit.
      std::fill(weight.begin(), weight.end(), 1.0);
      for (const auto& fr : b.frames)
        for (std::size_t i = 0; i < fr.X.size(); ++i) weight[fr.station[i]] = fr.weight[i];
      res.warnings.push_back("station weights: the reweighted fit did not converge; kept the previous weights");
      break;
    }
  }
  for (std::size_t i = 0; i < n_st; ++i)
    if (weight[i] < 1.0) res.station_weights.push_back({m.X_L[i], weight[i]});
}

// The loss acts on each point's 2-D residual norm, with the scale `--loss-scale` × the MAD noise
// of the (weighted) residuals, floored at 0.05 % of L: below it the data are effectively
// noise-free and a tiny scale would turn the fit into an ill-conditioned L1 problem.
void robust_pass(Bout& b, const Setup& s, const FitOptions& opt, JointFit& f, FitResult& res) {
  const std::vector<double> r = world_residuals(b, f, true);
  std::vector<double> absr(r.size());
  for (std::size_t i = 0; i < r.size(); ++i) absr[i] = std::abs(r[i]);
  std::nth_element(absr.begin(), absr.begin() + absr.size() / 2, absr.end());
  double sigma_mad = absr[absr.size() / 2] / 0.6745;
  const double loss_k = std::max(opt.loss_scale_sigma * sigma_mad * std::sqrt(2.0), 5e-4);
  bool outliers = false;
  for (std::size_t i = 0; i + 1 < r.size(); i += 2) outliers = outliers || std::hypot(r[i], r[i + 1]) > loss_k;
  if (opt.loss != Loss::none && outliers) {
    f.pb = std::make_unique<ceres::Problem>();
    solve(b, s, opt, opt.loss, loss_k, f, *f.pb, f.sum);
    res.iterations += static_cast<int>(f.sum.iterations.size());
  }
}

Eigen::Matrix<double, kNumParams, kNumParams, Eigen::RowMajor> parameter_covariance(const Bout& b, JointFit& f,
                                                                                    FitResult& res) {
  Eigen::Matrix<double, kNumParams, kNumParams, Eigen::RowMajor> cov;
  cov.setConstant(kNaN);
  // The placements are eliminated frame by frame (schur_covariance.cpp says why not
  // ceres::Covariance). Rank test: SuiteSparseQR's default tolerance, singular values below
  // 20 (m + n) eps of the largest, squared for the normal matrix's eigenvalues, so that the bouts
  // SPARSE_QR once gave standard errors keep them.
  const double rank_tolerance = 20.0 * (b.n_res + kNumParams) * std::numeric_limits<double>::epsilon();
  std::vector<double*> poses;
  for (auto& q : f.poses) poses.push_back(q.data());
  Eigen::MatrixXd c;
  if (schur_covariance(*f.pb, f.p.data(), poses, rank_tolerance * rank_tolerance, c)) {
    cov = c * (res.sigma_L * res.sigma_L);
  } else {
    res.warnings.push_back("covariance not computable (parameters not identifiable from this bout)");
  }
  return cov;
}

}  // namespace koi::fit::detail
