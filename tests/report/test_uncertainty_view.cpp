// The discretization uncertainty in the report: a bout whose sim/verification.json result.json
// points to shows each predicted number with its ± and the kind; a bout without it says the
// numerical error was not estimated and what the default grid is known to miss; a stale or
// malformed file is not shown as if it applied.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "koi/formats.hpp"
#include "koi/report.hpp"
#include "synth_ensemble.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path fresh_run(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("koi_report_gci_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  synth::write_run(d.string());
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The cells of the bout's uncertainty-table row for a quantity (its data-quantity key), tags
// stripped, or empty when the row is absent.
std::vector<std::string> row_cells(const std::string& section, const std::string& key) {
  const size_t a = section.find("<tr data-quantity=\"" + key + "\">");
  if (a == std::string::npos) return {};
  const std::string row = section.substr(a, section.find("</tr>", a) - a);
  std::vector<std::string> cells;
  for (size_t c = row.find("<td"); c != std::string::npos; c = row.find("<td", c + 1)) {
    const size_t open = row.find('>', c) + 1, close = row.find("</td>", open);
    std::string text, raw = row.substr(open, close - open);
    bool tag = false;
    for (char ch : raw) {
      if (ch == '<') tag = true;
      else if (ch == '>') tag = false;
      else if (!tag) text += ch;
    }
    cells.push_back(text);
  }
  return cells;
}

// The part of the page between a bout's heading and the next one.
std::string bout_section(const std::string& html, const std::string& bout) {
  const size_t a = html.find("<h2 id=\"bout-" + bout + "\">");
  if (a == std::string::npos) return "";
  const size_t b = html.find("<h2 id=", a + 1);
  return html.substr(a, b == std::string::npos ? std::string::npos : b - a);
}

// b1's simulation as if made with --verify: U_a with a GCI of 0.0123 L/T on a fine value of
// 0.0918 L/T, the net turn oscillatory (±1.5°), C_P divergent (no band).
void add_verification(const fs::path& run, bool pointed) {
  const fs::path sim = run / "bouts" / "b1" / "sim";
  auto q = [](double v1, double band, const char* kind, const char* unit, double ext) {
    return json{{"values", {v1, v1 * 0.95, v1 * 0.9}}, {"cells_per_length", {192, 147, 113}},
                {"band_abs", band > 0 ? json(band) : json(nullptr)}, {"kind", kind}, {"unit", unit},
                {"phi_ext", ext > 0 ? json(ext) : json(nullptr)}, {"p", ext > 0 ? json(1.1) : json(nullptr)}};
  };
  const json v = {{"format", "koi.verification/1"},
                  {"grids", {{{"cells_per_length", 192}}, {{"cells_per_length", 147}}, {{"cells_per_length", 113}}}},
                  {"quantities",
                   {{"U_a_L_per_T", q(0.0918, 0.0123, "monotonic", "L/T", 0.1012)},
                    {"turning_deg", q(-4.91, 1.5, "oscillatory", "deg", -1)},
                    {"C_P", q(0.014, -1, "divergent", "1/2 rho L^4/T^3 per unit span", -1)}}}};
  koi::write_file_atomic((sim / "verification.json").string(), v.dump(2));
  json r = json::parse(slurp(sim / "result.json"));
  r["cells_per_length"] = 192;
  if (pointed) r["verification"] = {{"file", "verification.json"}};
  koi::write_file_atomic((sim / "result.json").string(), r.dump(2));
}

}  // namespace

TEST(ReportDiscretization, VerifiedBoutShowsValuePlusMinusGciAndUnverifiedSaysSo) {
  const fs::path run = fresh_run("shown");
  add_verification(run, true);
  const koi::report::ReportSummary s = koi::report::build_report(run.string());
  const std::string html = slurp(s.html_path), b1 = bout_section(html, "b1"), b2 = bout_section(html, "b2");
  ASSERT_FALSE(b1.empty());
  // The table: each quantity's value, its ± band and the kind in words, the extrapolation where
  // made; without an ensemble the fit column says it was not estimated.
  EXPECT_NE(b1.find("<table class=\"uncertainty\">"), std::string::npos);
  const std::vector<std::string> ua = row_cells(b1, "U_a_L_per_T"), net_turn = row_cells(b1, "turning_deg"),
                                  cp = row_cells(b1, "C_P");
  ASSERT_EQ(ua.size(), 7u) << b1;
  EXPECT_EQ(ua[1], "0.0918");
  EXPECT_EQ(ua[2], "± 0.012");  // monotonic: Celik's GCI, a bound, no †
  EXPECT_NE(ua[3].find("extrapolated 0.1012"), std::string::npos) << ua[3];
  EXPECT_EQ(ua[4], "not estimated (no --ensemble)");
  EXPECT_EQ(ua[5], "not measured");
  ASSERT_EQ(net_turn.size(), 7u);
  EXPECT_EQ(net_turn[1], "-4.91");
  EXPECT_EQ(net_turn[2], "± 1.5 †");  // oscillatory: a spread, marked as not a bound
  EXPECT_NE(net_turn[3].find("half the range of the three grids"), std::string::npos);
  ASSERT_EQ(cp.size(), 7u);
  EXPECT_EQ(cp[2], "not estimated");
  EXPECT_NE(cp[3].find("divergent with the grid: not estimated"), std::string::npos);
  EXPECT_NE(b1.find("† Not a bound on the error"), std::string::npos);
  // C_P has no band, so the default grid's known bias is stated beside the table.
  EXPECT_NE(b1.find("Where the discretization error is not estimated, know what the grid misses"), std::string::npos);
  EXPECT_NE(b1.find("192, 147, 113 cells/L"), std::string::npos);
  // The predicted mean speed carries U_a's relative band: the synthetic prediction's mean speed
  // over the window times 0.0123 / 0.0918.
  const size_t speed = b1.find("mean speed: tracked ");
  ASSERT_NE(speed, std::string::npos);
  const std::string speed_line = b1.substr(speed, b1.find("</li>", speed) - speed);
  const size_t pm = speed_line.find("L/T ± ");
  ASSERT_NE(pm, std::string::npos) << speed_line;
  const size_t pred = speed_line.find("predicted ") + 10;
  const double predicted = std::stod(speed_line.substr(pred));
  char expected[32];
  std::snprintf(expected, sizeof expected, "%.2g ", predicted * 0.0123 / 0.0918);
  EXPECT_EQ(speed_line.substr(pm + std::string("L/T ± ").size(), std::string(expected).size()), expected) << speed_line;
  EXPECT_NE(speed_line.find("discretization of mean speed over the cycle U<sub>a</sub>: fine-grid GCI"), std::string::npos);
  // The predicted turn carries the net turn's band, named oscillatory.
  const size_t turn = b1.find("turning angle: tracked ");
  ASSERT_NE(turn, std::string::npos);
  EXPECT_NE(b1.substr(turn, 400).find("° ± 1.5 "), std::string::npos) << b1.substr(turn, 400);
  // The agreement table carries them too.
  const size_t summary = html.find("<table id=\"summary\">");
  EXPECT_NE(html.substr(summary, html.find("</table>", summary) - summary).find("discretization of net turn θ<sub>t</sub>"),
            std::string::npos);
  // b2 was simulated without --verify.
  ASSERT_FALSE(b2.empty());
  EXPECT_NE(b2.find("Numerical error not estimated."), std::string::npos);
  EXPECT_NE(b2.find("13–17 % below"), std::string::npos);
  EXPECT_NE(b2.find("The fit's own error was not propagated either"), std::string::npos);
  EXPECT_EQ(b2.find("<table class=\"uncertainty\">"), std::string::npos);
  fs::remove_all(run);
}

TEST(ReportDiscretization, StaleFileIsNotShownAndMalformedOneNamesTheFile) {
  const fs::path run = fresh_run("stale");
  add_verification(run, false);  // result.json rewritten by a later plain run: no pointer
  std::string b1 = bout_section(slurp(koi::report::build_report(run.string()).html_path), "b1");
  EXPECT_EQ(b1.find("<table class=\"uncertainty\">"), std::string::npos);
  EXPECT_NE(b1.find("Numerical error not estimated."), std::string::npos);
  EXPECT_NE(b1.find("belongs to an earlier run"), std::string::npos);

  add_verification(run, true);
  const fs::path file = run / "bouts" / "b1" / "sim" / "verification.json";
  std::ofstream(file) << "{\"format\": \"koi.verification/1\", \"quantities\": ";
  try {
    koi::report::build_report(run.string());
    ADD_FAILURE() << "a malformed verification.json was accepted";
  } catch (const koi::report::ReportError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string() + ": malformed JSON"), std::string::npos) << e.what();
  }
  std::ofstream(file) << R"({"format": "koi.simulate-result/1"})";
  try {
    koi::report::build_report(run.string());
    ADD_FAILURE() << "a file of another format was accepted";
  } catch (const koi::report::ReportError& e) {
    EXPECT_NE(std::string(e.what()).find("not a koi.verification/1 file"), std::string::npos) << e.what();
  }
  fs::remove_all(run);
}

namespace {

// The 2.5 / 97.5 % quantiles of b1's ensemble.json, chosen by hand: half-widths 0.007 L/T, 0.7°
// and 0.001 for U_a, the net turn and C_P.
void add_ensemble_quantities(const fs::path& run, const char* kind) {
  const fs::path file = run / "bouts" / "b1" / "sim" / "ensemble.json";
  json e = json::parse(slurp(file));
  e["kind"] = kind;
  auto q = [](double nominal, double lo, double hi) {
    return json{{"nominal", nominal}, {"mean", 0.5 * (lo + hi)}, {"sd", (hi - lo) / 4}, {"q025", lo}, {"q975", hi}, {"n", 4}};
  };
  e["quantities"] = {{"U_a_L_per_T", q(0.0918, 0.085, 0.099)}, {"turning_deg", q(-4.91, -5.6, -4.2)},
                     {"C_P", q(0.014, 0.013, 0.015)}};
  koi::write_file_atomic(file.string(), e.dump(1));
}

// The row of the bout's result table for KEY (e.g. "last_cycle.C_P"), tags stripped.
std::string result_row(const std::string& section, const std::string& key) {
  const size_t t = section.find("<table class=\"result\">");
  const size_t a = section.find("<td class=\"l\">" + key + "</td>", t);
  if (t == std::string::npos || a == std::string::npos) return "no row";
  std::string text;
  bool tag = false;
  for (char ch : section.substr(a, section.find("</tr>", a) - a)) {
    if (ch == '<') tag = true;
    else if (ch == '>') tag = false, text += '|';
    else if (!tag) text += ch;
  }
  return text;
}

}  // namespace

// Issue 17: wherever the page shows a predicted number it carries its ± or says that it was not
// estimated: the bout's table (discretization and fit), the result table, the summary and the
// across-bouts plots' notes; a sensitivity ensemble is never shown as the fit's error.
TEST(ReportUncertainty, EveryPredictedNumberCarriesItsErrorOrSaysItWasNotEstimated) {
  const fs::path run = fresh_run("every");
  synth::write_ensemble_b1(run.string());
  add_ensemble_quantities(run, "fit");
  add_verification(run, true);
  std::string html = slurp(koi::report::build_report(run.string()).html_path);
  std::string b1 = bout_section(html, "b1"), b2 = bout_section(html, "b2");
  const std::vector<std::string> ua = row_cells(b1, "U_a_L_per_T"), cp = row_cells(b1, "C_P");
  ASSERT_EQ(ua.size(), 7u) << b1;
  EXPECT_EQ(ua[4], "± 0.007 (0.085 … 0.099, 4 members)");
  ASSERT_EQ(cp.size(), 7u);
  EXPECT_EQ(cp[4], "± 0.001 (0.013 … 0.015, 4 members)");
  // The result table: the verified and ensembled figures with both parts, the others "not estimated".
  EXPECT_NE(result_row(b1, "last_cycle.U_a_L_per_T").find("± 0.012 discretization, ± 0.007 fit"), std::string::npos)
      << result_row(b1, "last_cycle.U_a_L_per_T");
  // C_P's discretization is divergent in b1's verification.json: said beside its fit part.
  EXPECT_NE(result_row(b1, "last_cycle.C_P").find("|discretization not estimated (divergent), ± 0.001 fit|"),
            std::string::npos) << result_row(b1, "last_cycle.C_P");
  EXPECT_NE(result_row(b2, "last_cycle.C_P").find("|not estimated|"), std::string::npos) << result_row(b2, "last_cycle.C_P");
  // The summary: b1 has both parts, b2 neither, and says so.
  const size_t s = html.find("<table id=\"summary\">");
  const std::string summary = html.substr(s, html.find("</table>", s) - s);
  auto summary_row = [&](const std::string& bout) {
    const size_t a = summary.find("<td class=\"l\">" + bout + "</td>");
    return a == std::string::npos ? std::string("no row") : summary.substr(a, summary.find("</tr>", a) - a);
  };
  const std::string row_b1 = summary_row("b1"), row_b2 = summary_row("b2");
  EXPECT_EQ(row_b1.find("not estimated)"), std::string::npos) << row_b1;
  EXPECT_NE(row_b2.find("(uncertainty not estimated)"), std::string::npos) << row_b2;
  // Each across-bouts plot says which bouts' predicted bars hold which parts.
  const std::string speed_svg = slurp(run / "report" / "across_speed.svg");
  EXPECT_NE(speed_svg.find("predicted bars: fit + GCI in 1 of 2 bouts; none (not estimated) in 1 of 2 bouts"),
            std::string::npos);

  // The same members as a sensitivity ensemble: their spread is in its own column, not "(fit)".
  add_ensemble_quantities(run, "sensitivity");
  html = slurp(koi::report::build_report(run.string()).html_path);
  b1 = bout_section(html, "b1");
  const std::vector<std::string> ua_s = row_cells(b1, "U_a_L_per_T");
  ASSERT_EQ(ua_s.size(), 7u);
  EXPECT_EQ(ua_s[4], "not estimated (no --ensemble)");
  EXPECT_EQ(ua_s[5], "± 0.007 (0.085 … 0.099, 4 members)");
  EXPECT_EQ(html.find("(fit)"), std::string::npos);
  EXPECT_NE(slurp(run / "report" / "across_speed.svg").find("predicted bars: GCI only (no fit ensemble) in 1 of 2 bouts"),
            std::string::npos);
  EXPECT_NE(slurp(run / "report" / "bout_b1_trajectory.svg").find("sensitivity ensemble, 4 members"), std::string::npos);
  fs::remove_all(run);
}
