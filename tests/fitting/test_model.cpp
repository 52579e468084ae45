// The fit's Eq. (1) (fitting/src/model.hpp, on koi/eq1.hpp) in its own parameters must be the
// case it writes, or a perfect fit would still disagree with the simulation that reads the result.
#include <gtest/gtest.h>

#include <filesystem>

#include "../../fitting/src/model.hpp"
#include "synth.hpp"

namespace {
using namespace koi::fit::detail;

std::array<double, kNumParams> params_of(const koi::UndulationModel& k) {
  std::array<double, kNumParams> p{};
  p[kA] = k.A_max_L;
  p[kLambda] = k.lambda_L;
  p[kT] = 1.0;  // time in units of T below
  p[kPhi0] = k.phi0_rad;
  p[kAlpha] = 0.0;
  p[kOnset] = k.burst_envelope.onset_T;
  p[kBurst] = k.burst_envelope.burst_T;
  p[kRamp] = 2.0 * k.burst_envelope.ramp_T / k.burst_envelope.burst_T;
  p[kB1] = k.bend.linear_L;
  p[kB2] = k.bend.quadratic_L;
  p[kX0] = k.X0_L;
  return p;
}

TEST(FittingModel, LateralOffsetMatchesKinematicsLibrary) {
  for (const char* name : {"mt", "ht"}) {
    koi::Case c = koi::test::paper_case(name);
    c.kinematics.bend = {0.03, -0.05};
    auto p = params_of(c.kinematics);
    const auto m = eq1_parameters(p.data());
    for (double t = 0.0; t < 1.6; t += 0.037)
      for (double X = 0.0; X <= 1.0; X += 0.05) {
        double d, s;
        lateral(m, X, t, burst_envelope(p.data(), t, false), d, s);
        EXPECT_NEAR(d, c.kinematics.lateral_offset_L(X, t), 1e-12) << name << " X=" << X << " t=" << t;
        EXPECT_NEAR(s, c.kinematics.slope(X, t), 1e-12) << name << " X=" << X << " t=" << t;
      }
  }
}

// A fitted bout, its parameter vector as fit.parameters reports it and the case koi fit writes.
struct FittedBout {
  koi::fit::FitResult r;
  std::array<double, kNumParams> p{};
  bool cruise = false;
};

FittedBout fit_bout(const koi::test::Synth& s, const std::string& tag) {
  const std::string dir = koi::test::temp_dir(tag);
  koi::write_midlines_csv(koi::test::synth_midlines(s), dir + "/bout.csv");
  koi::fit::FitOptions o;
  o.mode = s.c.kinematics.burst_envelope.kind == koi::BurstEnvelope::Kind::cruise ? "cruise" : "auto";
  FittedBout b;
  b.r = koi::fit::fit_file(dir + "/bout.csv", {}, o);
  std::filesystem::remove_all(dir);
  b.cruise = b.r.mode == "cruise";
  for (int j = 0; j < kNumParams; ++j)
    if (const auto* q = b.r.find(kParamNames[j])) b.p[j] = q->value;
  // A cruise reports no onset: its phase is counted from the first frame (docs/fitting.md).
  if (b.cruise) b.p[kOnset] = b.r.window_start_s;
  return b;
}

// The two parameterisations differ (a1 from X0 and the shape α; the ramp as a fraction of half
// the burst; recording time against t = 0 at the onset), and the case is built from the fit's
// result (fit.cpp). Compared at every 0.01 L and at X0 ± 1e-9, from before the onset through
// both ramps and the plateau to the window's end; and the case's inextensible midline
// (DeformingBody) against the fit's own (its Simpson rule on the stations).
void expect_case_is_the_fits_midline(const FittedBout& b, const std::string& what) {
  const auto& k = b.r.model;
  const double* p = b.p.data();
  const auto m = eq1_parameters(p);
  std::vector<double> Xs;
  for (int i = 0; i <= 100; ++i) Xs.push_back(i / 100.0);
  Xs.push_back(k.X0_L - 1e-9);
  Xs.push_back(k.X0_L + 1e-9);
  int on_rise = 0, on_fall = 0, plateau = 0, outside = 0;
  for (double t = b.r.window_start_s; t <= b.r.window_end_s; t += 0.0023 * k.T_s) {
    const double tT = (t - b.r.time_origin_s) / k.T_s;
    const double a2 = burst_envelope(p, t, b.cruise);
    ASSERT_NEAR(k.burst_envelope.value(tT), a2, 1e-13) << what << " t=" << t;
    if (a2 == 1.0) ++plateau;
    else if (a2 == 0.0) ++outside;
    else ++(phase_time(p, t) < 0.5 * p[kBurst] ? on_rise : on_fall);
    for (double X : Xs) {
      double d, s;
      lateral(m, X, phase_time(p, t), a2, d, s);
      EXPECT_NEAR(k.lateral_offset_L(X, tT), d, 1e-12) << what << " X=" << X << " t=" << t;
      EXPECT_NEAR(k.slope(X, tT), s, 1e-12) << what << " X=" << X << " t=" << t;
    }
  }
  if (!b.cruise) {
    EXPECT_GT(on_rise, 5) << what;
    EXPECT_GT(on_fall, 5) << what;
    EXPECT_GT(outside, 5) << what;
  }
  EXPECT_GT(plateau, 5) << what;

  koi::DeformingBody body(k, b.r.shape, 400);
  std::vector<double> X;
  for (int i = 0; i <= 20; ++i) X.push_back(i / 20.0);
  double worst = 0.0;
  for (double t = b.r.window_start_s; t <= b.r.window_end_s; t += 0.05 * k.T_s) {
    const koi::BodyState st = body.at((t - b.r.time_origin_s) / k.T_s);
    double x[21], y[21];
    head_frame_points(p, X.data(), 21, t, b.cruise, x, y);
    for (int i = 0; i <= 20; ++i) worst = std::max(worst, (st.head_frame_L[i * 20] - koi::Vec2(x[i], y[i])).norm());
  }
  EXPECT_LT(worst, 1e-4) << what;  // the two quadratures, as in HeadFrameMidlineMatchesDeformingBody
}

TEST(FittingModel, CaseWrittenFromABurstFitIsTheFitsOwnMidline) {
  koi::test::Synth s;
  s.c = koi::test::paper_case("ht");
  auto& k = s.c.kinematics;
  // A linear part in a1 and a bend, so that α and d0 are fitted away from zero.
  k.amplitude_envelope.coefficients = koi::eq1::a1_coefficients_of_shape(k.X0_L, 0.4);
  k.bend = {0.02, -0.03};
  s.end_T = 1.6;
  const FittedBout b = fit_bout(s, "mapping_ht");
  ASSERT_TRUE(b.r.converged) << b.r.message;
  ASSERT_EQ(b.r.mode, "HT");
  EXPECT_GT(b.p[kAlpha], 0.2);
  expect_case_is_the_fits_midline(b, "HT");
}

TEST(FittingModel, CaseWrittenFromACruiseFitIsTheFitsOwnMidline) {
  koi::test::Synth s;
  s.c = koi::test::paper_case("mt");
  s.c.kinematics.burst_envelope.kind = koi::BurstEnvelope::Kind::cruise;
  s.start_T = 0.0;
  s.end_T = 2.5;
  const FittedBout b = fit_bout(s, "mapping_cruise");
  ASSERT_TRUE(b.r.converged) << b.r.message;
  ASSERT_TRUE(b.cruise);
  expect_case_is_the_fits_midline(b, "cruise");
}

TEST(FittingModel, HeadFrameMidlineMatchesDeformingBody) {
  for (const char* name : {"mt", "ht"}) {
    koi::Case c = koi::test::paper_case(name);
    koi::DeformingBody body(c.kinematics, c.body, 400);
    auto p = params_of(c.kinematics);
    std::vector<double> X;
    for (int i = 0; i <= 20; ++i) X.push_back(i / 20.0);
    double worst = 0.0;
    for (double t = 0.0; t < 1.6; t += 0.05) {
      koi::BodyState st = body.at(t);
      double x[21], y[21];
      head_frame_points(p.data(), X.data(), 21, t, false, x, y);
      for (int i = 0; i <= 20; ++i) {
        koi::Vec2 ref = st.head_frame_L[i * 20];
        worst = std::max(worst, (ref - koi::Vec2(x[i], y[i])).norm());
      }
    }
    // One Simpson panel per 0.05 L station gap against the library's 3-point Gauss rule on 400
    // intervals: 1e-4 L is a hundred times below 1 % L tracking noise.
    EXPECT_LT(worst, 1e-4) << name;
  }
}

}  // namespace
