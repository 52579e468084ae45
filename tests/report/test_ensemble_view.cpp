// The report's fit-propagated uncertainty (report/src/ensemble_view.cpp) on the synthetic run
// with a known ensemble (synth_ensemble.hpp): the 95 % half-widths from the members, the
// agreement verdicts with and without a discretization band, and the trajectory band.
#include <filesystem>

#include <unistd.h>

#include <gtest/gtest.h>

#include "../../report/src/page.hpp"
#include "koi/formats.hpp"
#include "synth_ensemble.hpp"

namespace fs = std::filesystem;
using namespace koi::report;
using namespace koi::report::detail;

namespace {

fs::path run_with_ensemble(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("koi_report_ensemble_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  synth::write_run(d.string());
  synth::write_ensemble_b1(d.string());
  return d;
}

const Bout& bout(const detail::Run& r, const std::string& name) {
  for (const Bout& b : r.bouts)
    if (b.name == name) return b;
  throw std::runtime_error("no bout " + name);
}

// The last cell of the agreement table's row for this bout and quantity.
std::string verdict(const std::string& html, const std::string& bout, const std::string& quantity) {
  const std::string key = "<td class=\"l\">" + bout + "</td><td class=\"l\">" + quantity + "</td>";
  const size_t row = html.find(key);
  if (row == std::string::npos) return "no row";
  const size_t end = html.find("</tr>", row), cell = html.rfind("<td class=\"l\">", end);
  return html.substr(cell, end - cell);
}

}  // namespace

TEST(EnsembleView, MembersGiveTheFitIntervalOverTheComparisonWindow) {
  const fs::path dir = run_with_ensemble("interval");
  const detail::Run run = load_run(dir.string());
  const Bout& b1 = bout(run, "b1");
  ASSERT_TRUE(b1.ensemble);
  EXPECT_EQ(b1.ensemble->tracks.size(), 4u);
  const BoutRow r = compare_bout(b1);
  ASSERT_TRUE(r.compared);
  EXPECT_EQ(r.ensemble_members, 4);
  // Type-7 quantiles of 4 sorted values: q025 lies 0.075 of the way from the first to the second,
  // q975 0.925 of the way from the third to the fourth, so (q975 − q025) / 2 of δ = ±0.01, ±0.02
  // is 0.01925, and of γ = ±0.5°, ±1° it is 0.9625°.
  // Members share the nominal's samples, so their mean speeds are (1 + δ) times the nominal's.
  EXPECT_NEAR(r.speed_fit_ci_L_per_T, 0.01925 * r.metrics.mean_speed_predicted_L_per_T, 1e-9);
  const double window_T = r.metrics.window_end_T - r.metrics.window_start_T;
  EXPECT_NEAR(r.turning_fit_ci_deg, 0.9625 * window_T / synth::kBoutT, 1e-6);
  // The final heading error moves with γ_k's share at the window's end: the same quantiles.
  EXPECT_NEAR(r.final_heading_fit_ci_deg, 0.9625 * r.metrics.window_end_T / synth::kBoutT, 1e-6);
  EXPECT_GT(r.rms_distance_fit_ci_L, 0.0);
  // Without verification.json the predicted error bars are the fit's alone.
  EXPECT_TRUE(std::isnan(r.speed_gci_L_per_T));
  EXPECT_DOUBLE_EQ(r.speed_predicted_ci_L_per_T, r.speed_fit_ci_L_per_T);
  EXPECT_DOUBLE_EQ(r.turning_predicted_ci_deg, r.turning_fit_ci_deg);
  // b2 has no ensemble: no predicted error bars.
  const BoutRow r2 = compare_bout(bout(run, "b2"));
  EXPECT_TRUE(std::isnan(r2.speed_predicted_ci_L_per_T));
  fs::remove_all(dir);
}

TEST(EnsembleView, AgreementIsDecidedOnTheCombinedUncertainty) {
  const fs::path dir = run_with_ensemble("agree");
  std::string html = koi::read_file(build_report(dir.string()).html_path);
  // b1's prediction is 10 % fast and turns 5° more, far outside ±2 % and ±1° of the fit.
  EXPECT_NE(verdict(html, "b1", "mean speed (L/T)").find("<b>differ</b> (discretization error not included)"),
            std::string::npos) << verdict(html, "b1", "mean speed (L/T)");
  EXPECT_NE(verdict(html, "b1", "turning angle (°)").find("<b>differ</b>"), std::string::npos);
  EXPECT_NE(verdict(html, "b2", "mean speed (L/T)").find("not decided"), std::string::npos);
  EXPECT_NE(html.find(" ± "), std::string::npos);
  EXPECT_NE(html.find("(fit)"), std::string::npos);
  // A discretization band wider than the differences: U_a ± 20 %, the turn ± 6°.
  koi::write_file_atomic((dir / "bouts" / "b1" / "sim" / "verification.json").string(),
                         R"({"format": "koi.verification/1", "quantities": {
                             "U_a_L_per_T": {"values": [0.1, 0.09, 0.08], "band_abs": 0.02},
                             "turning_deg": {"values": [-5.0, -4.0, -2.0], "band_abs": 6.0}}})");
  // Left by an earlier run: result.json does not point to it, so it does not count.
  html = koi::read_file(build_report(dir.string()).html_path);
  EXPECT_NE(verdict(html, "b1", "mean speed (L/T)").find("<b>differ</b> (discretization error not included)"),
            std::string::npos) << verdict(html, "b1", "mean speed (L/T)");
  const fs::path result = dir / "bouts" / "b1" / "sim" / "result.json";
  nlohmann::json r = nlohmann::json::parse(koi::read_file(result.string()));
  r["verification"] = {{"file", "verification.json"}};
  koi::write_file_atomic(result.string(), r.dump(2));
  html = koi::read_file(build_report(dir.string()).html_path);
  EXPECT_EQ(verdict(html, "b1", "mean speed (L/T)"), "<td class=\"l\"><b>agree</b></td>");
  EXPECT_EQ(verdict(html, "b1", "turning angle (°)"), "<td class=\"l\"><b>agree</b></td>");
  EXPECT_NE(html.find("(GCI)"), std::string::npos);
  fs::remove_all(dir);
}

TEST(EnsembleView, TheTrajectoryFigureShowsTheMembersAndTheBand) {
  const fs::path dir = run_with_ensemble("band");
  build_report(dir.string());
  const std::string svg = koi::read_file((dir / "report" / "bout_b1_trajectory.svg").string());
  EXPECT_NE(svg.find("fit ensemble, 4 members"), std::string::npos);
  EXPECT_NE(svg.find("95 % interval of the c.m. (fit)"), std::string::npos);
  const std::string svg2 = koi::read_file((dir / "report" / "bout_b2_trajectory.svg").string());
  EXPECT_EQ(svg2.find("fit ensemble"), std::string::npos);
  // The members in the speed and turning histories too, and the turning note's predicted ± fit;
  // b2, without an ensemble, says its turn's uncertainty was not estimated.
  EXPECT_NE(koi::read_file((dir / "report" / "bout_b1_speed.svg").string()).find("fit ensemble, 4 members"), std::string::npos);
  const std::string turn1 = koi::read_file((dir / "report" / "bout_b1_turning.svg").string());
  EXPECT_NE(turn1.find("fit ensemble, 4 members"), std::string::npos);
  EXPECT_NE(turn1.find("° ± 0.9"), std::string::npos);
  EXPECT_NE(koi::read_file((dir / "report" / "bout_b2_turning.svg").string()).find("(uncertainty not estimated)"),
            std::string::npos);
  // A malformed ensemble.json is named.
  koi::write_file_atomic((dir / "bouts" / "b1" / "sim" / "ensemble.json").string(), R"({"format": "koi.other/1"})");
  try {
    build_report(dir.string());
    FAIL() << "no error";
  } catch (const ReportError& e) {
    EXPECT_NE(std::string(e.what()).find("ensemble.json: format is not koi.ensemble/1"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}
