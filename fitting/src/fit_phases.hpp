// The phases of fit_recording (fit.cpp), in the order it runs them. The bout and its starting
// values are prepared in fit.cpp; the Ceres solves, from the cheap multi-start to the covariance,
// are in fit_solve.cpp. Internal to koi_fitting.
#pragma once

#include <array>
#include <memory>
#include <utility>
#include <vector>

#include <ceres/ceres.h>

#include "costs.hpp"
#include "koi/fitting.hpp"

namespace koi::fit::detail {

using Params = std::array<double, kNumParams>;

// The bout being fitted: the frames of its window with their valid points, where each frame's
// rigid placement starts (the data's own head frame), and the tail's offsets over the active part
// for the period guesses.
struct Bout {
  std::string source;
  bool cruise = false;
  const Burst* burst = nullptr;  // the burst fitted; null when cruising
  double win_a = 0.0, win_b = 0.0;  // the frames used (recording time, s)
  double act_a = 0.0, act_b = 0.0;  // the tail's activity within them
  double dt = 0.0;                  // mean frame interval of the recording
  double span = 0.0;                // the active time, at least four frames
  std::vector<FramePoints> frames;
  std::vector<Vec2> pose_xy;
  std::vector<double> pose_heading;
  std::vector<double> tail_t, tail_d;  // head-frame offset of the tail tip, active frames only
  int n_res = 0;                       // residuals: two per point
};

// Where the parameters may go and which are held.
struct Setup {
  double lo[kNumParams], hi[kNumParams];
  std::vector<int> fixed;  // sorted
  int n_free = 0;          // free parameters, the placements' three per frame included
  bool is_fixed(int i) const;
  // A fitted parameter other than α (whose bound 0 is a shape) on its lower or upper bound.
  bool free_on_lower(const Params& p, int i) const;
  bool free_on_upper(const Params& p, int i) const;
  bool on_bound(const Params& p) const;
};

// The joint world fit: the global parameters, one rigid placement per frame, the problem they
// were last solved in (ceres::Covariance needs it) and its summary. Neither copied nor moved:
// the problem points at p and the poses where they are.
struct JointFit {
  JointFit() = default;
  JointFit(const JointFit&) = delete;
  JointFit& operator=(const JointFit&) = delete;
  Params p{};
  std::vector<std::array<double, 3>> poses;
  std::unique_ptr<ceres::Problem> pb;
  ceres::Solver::Summary sum;
  double fit_sigma(const ceres::Solver::Summary& s, const Bout& b, const Setup& setup) const;
};

// The starts after their fit on the cheap head-frame problem: the first of the lowest cost, and
// all of them ranked by cost.
struct RankedStarts {
  Params best{};
  std::vector<std::pair<double, Params>> ranked;
};

// fit_solve.cpp, in order:
// The starts fitted on the head-frame problem; sets res.start_used to the best.
RankedStarts rank_starts(const Bout& b, const Setup& s, const std::vector<Params>& starts, const FitOptions& opt,
                         FitResult& res);
// The joint fit from the best start, and from the next-ranked ones while it looks stuck
// (a parameter on its bound, or a residual above the data's own noise sigma_data).
void joint_fit(Bout& b, const Setup& s, const RankedStarts& starts, double sigma_data, const FitOptions& opt, JointFit& f,
               FitResult& res);
// World residuals of the fit per coordinate, frame by frame (weighted: by the station weights).
std::vector<double> world_residuals(const Bout& b, const JointFit& f, bool weighted);
// The end stations reweighted by their residuals and the fit redone (docs/fitting.md).
void reweight_end_stations(Bout& b, const Setup& s, const Midlines& m, const FitOptions& opt, JointFit& f, FitResult& res);
// The robust loss's pass, when some point lies beyond its scale.
void robust_pass(Bout& b, const Setup& s, const FitOptions& opt, JointFit& f, FitResult& res);
// The fitted parameters' covariance, scaled by the noise estimate (NaN when not computable).
Eigen::Matrix<double, kNumParams, kNumParams, Eigen::RowMajor> parameter_covariance(const Bout& b, JointFit& f,
                                                                                    FitResult& res);

// Noise seen in the data alone: second differences in time of each point (the body moves smoothly
// from frame to frame, the noise does not); infinite when too few points show it.
double data_noise(const std::vector<FramePoints>& frames);

}  // namespace koi::fit::detail
