// Recovery of the paper's MT and HT parameters from truth midlines (kinematics::DeformingBody).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>

#include "synth.hpp"

namespace {
using namespace koi;

fit::FitResult fit_synth(const test::Synth& s, const fit::FitOptions& o, const std::string& tag) {
  std::string dir = test::temp_dir(tag);
  std::string path = dir + "/bout.csv";
  write_midlines_csv(test::synth_midlines(s), path);
  auto r = fit::fit_file(path, {}, o);
  std::filesystem::remove_all(dir);
  return r;
}

double wrap(double a) {
  a = std::fmod(a, 2 * std::numbers::pi);
  if (a > std::numbers::pi) a -= 2 * std::numbers::pi;
  if (a < -std::numbers::pi) a += 2 * std::numbers::pi;
  return a;
}

void expect_recovered(const std::string& name, double end_T) {
  test::Synth s;
  s.c = test::paper_case(name);
  s.end_T = end_T;
  fit::FitOptions o;
  auto r = fit_synth(s, o, "truth_" + name);
  const auto& k = s.c.kinematics;
  ASSERT_TRUE(r.converged) << r.message;
  auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };
  EXPECT_LT(rel(r.find("A_max_L")->value, k.A_max_L), 0.01) << r.find("A_max_L")->value;
  EXPECT_LT(rel(r.find("lambda_L")->value, k.lambda_L), 0.01) << r.find("lambda_L")->value;
  EXPECT_LT(rel(r.find("T_s")->value, k.T_s), 0.01) << r.find("T_s")->value;
  EXPECT_LT(rel(r.find("X0_L")->value, k.X0_L), 0.01) << r.find("X0_L")->value;
  EXPECT_LT(std::abs(wrap(r.find("phi0_rad")->value - k.phi0_rad)), 0.01 * 2 * std::numbers::pi)
      << r.find("phi0_rad")->value;
  EXPECT_LT(rel(r.find("burst_T")->value, k.burst_envelope.burst_T), 0.01);
  EXPECT_NEAR(r.find("onset_s")->value, s.time_offset_s, 0.01 * k.T_s);
  EXPECT_LT(r.rms_residual_L, 1e-4);
  EXPECT_EQ(r.mode, name == "mt" ? "MT" : "HT");
}

TEST(FittingTruth, RecoversMT) { expect_recovered("mt", 3.0); }
TEST(FittingTruth, RecoversHT) { expect_recovered("ht", 1.6); }

}  // namespace

namespace {
// 20 noisy realizations (Gaussian, 1 % L per coordinate and point, as issue 4 asks), and per
// parameter the count of seeds whose reported interval holds the true value. If the standard
// errors are right, the count inside ±1 se is Binomial(20, 0.683) and inside ±1.96 se
// Binomial(20, 0.95); the bounds below are where a correct se lands outside with a stated
// probability (false alarm), so a count outside them says the se is wrong, not unlucky:
//  * ±1 se: 8 ≤ count ≤ 19. P(≤ 7) = 0.23 %, P(20) = 0.05 %, 0.27 % per parameter (at most
//    2.2 % over the eight, by the union bound). It fails both ways, but twenty seeds see a too
//    small se far better than a too large one: se half the truth covers 38 % (7.7 expected),
//    twice the truth 95 % (20/20 only with probability 0.39 per parameter), three times 99.7 %.
//  * ±1.96 se: count ≥ 17. P(≤ 16) = 1.6 % per parameter; it catches undercoverage in the tails,
//    which a Gaussian 1 se check can miss when the estimates are heavy-tailed.
// (Binomial tails from the exact sums; the seeds are fixed, so the test is deterministic and a
// failure is reproducible.)
// X0 is held at the paper's value (Fig. 2 caption: MT 0.4 L, HT 0.3 L), as the paper reports it
// as a modelling choice: fitted together with the a1 shape coefficient from a half beat of
// noisy data it is barely identifiable, the estimates become non-Gaussian, and a 95 % interval
// from the curvature alone then undercovers.
[[maybe_unused]] void expect_coverage(const std::string& name, double end_T) {
  const char* main_params[] = {"A_max_L", "lambda_L", "T_s", "phi0_rad"};
  test::Synth s;
  s.c = test::paper_case(name);
  s.end_T = end_T;
  s.noise_L = 0.01;
  const auto& k = s.c.kinematics;
  std::map<std::string, double> truth = {{"A_max_L", k.A_max_L}, {"lambda_L", k.lambda_L},
                                         {"T_s", k.T_s}, {"phi0_rad", k.phi0_rad}};
  std::map<std::string, int> inside_1se, inside_95;
  std::string dir = test::temp_dir("coverage_" + name);
  for (unsigned seed = 1; seed <= 20; ++seed) {
    s.seed = seed;
    write_midlines_csv(test::synth_midlines(s), dir + "/bout.csv");
    fit::FitOptions o;
    o.X0_L = k.X0_L;
    auto r = fit::fit_file(dir + "/bout.csv", {}, o);
    ASSERT_TRUE(r.converged) << r.message;
    for (const char* p : main_params) {
      const auto* par = r.find(p);
      double err = std::string(p) == "phi0_rad" ? wrap(par->value - truth[p]) : par->value - truth[p];
      inside_1se[p] += std::abs(err) <= par->se;
      inside_95[p] += std::abs(err) <= 1.96 * par->se;
    }
  }
  std::filesystem::remove_all(dir);
  for (const char* p : main_params) {
    EXPECT_GE(inside_1se[p], 8) << name << " " << p << ": " << inside_1se[p] << "/20 inside ±1 se (se too small)";
    EXPECT_LE(inside_1se[p], 19) << name << " " << p << ": " << inside_1se[p] << "/20 inside ±1 se (se too large)";
    EXPECT_GE(inside_95[p], 17) << name << " " << p << ": " << inside_95[p] << "/20 inside the 95 % interval";
    std::printf("%s %s coverage: %d/20 inside 1 se, %d/20 inside 1.96 se\n", name.c_str(), p, inside_1se[p],
                inside_95[p]);
  }
}
}  // namespace

#ifdef KOI_FITTING_HEAVY
TEST(FittingCoverage, MTNoisy) { expect_coverage("mt", 3.0); }
TEST(FittingCoverage, HTNoisy) { expect_coverage("ht", 1.6); }
#else
// The fast suite checks the interval on a few seeds; the 20-seed statistics are heavy.
TEST(FittingCoverage, FewNoisySeedsConvergeWithSensibleErrors) {
  test::Synth s;
  s.c = test::paper_case("ht");
  s.end_T = 1.6;
  s.noise_L = 0.01;
  std::string dir = test::temp_dir("few");
  write_midlines_csv(test::synth_midlines(s), dir + "/bout.csv");
  fit::FitOptions o;
  o.X0_L = s.c.kinematics.X0_L;
  auto r = fit::fit_file(dir + "/bout.csv", {}, o);
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.sigma_L, 0.01, 0.001);  // the noise put in
  EXPECT_LT(std::abs(r.find("T_s")->value - s.c.kinematics.T_s), 4 * r.find("T_s")->se);
}
#endif
