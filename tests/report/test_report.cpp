#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>

#include <unistd.h>

#include <gtest/gtest.h>

#include "koi/formats.hpp"
#include "koi/report.hpp"
#include "synth_run.hpp"

namespace fs = std::filesystem;
using namespace koi::report;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("koi_report_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

size_t count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

// The numbers printed right after each occurrence of `prefix`.
std::vector<double> numbers_after(const std::string& text, const std::string& prefix) {
  std::vector<double> out;
  for (size_t p = text.find(prefix); p != std::string::npos; p = text.find(prefix, p + 1))
    out.push_back(std::strtod(text.c_str() + p + prefix.size(), nullptr));
  return out;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

class SyntheticRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = temp_dir("synthetic");
    synth::write_run(dir_.string());
    summary_ = build_report(dir_.string());
    html_ = koi::read_file(summary_.html_path);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static inline fs::path dir_;
  static inline ReportSummary summary_;
  static inline std::string html_;
};

}  // namespace

TEST_F(SyntheticRun, WritesOnePageWithEveryFigureInline) {
  EXPECT_EQ(summary_.html_path, (dir_ / "report.html").string());
  EXPECT_EQ(summary_.bouts, 3);
  EXPECT_EQ(summary_.bouts_compared, 2);
  EXPECT_EQ(summary_.figures, synth::kFiguresTotal);
  EXPECT_EQ(count(html_, "<figure class=\"koi-figure\""), size_t(synth::kFiguresTotal));
  EXPECT_EQ(count(html_, "src=\"data:image/svg+xml;base64,"), size_t(synth::kFiguresTotal));
  // Self-contained: no scripts, no external resources.
  EXPECT_EQ(html_.find("<script"), std::string::npos);
  EXPECT_EQ(html_.find("http"), std::string::npos);
  EXPECT_EQ(html_.find("<link"), std::string::npos);
}

TEST_F(SyntheticRun, EveryFigureAlsoAsPngAndSvg) {
  for (const char* stem : {"bout_b1_trajectory", "bout_b1_speed", "bout_b1_heading", "bout_b1_turning", "bout_b1_forces",
                           "bout_b1_vorticity", "bout_b2_trajectory", "bout_b2_forces", "bout_b3_trajectory",
                           "across_turning", "across_speed"}) {
    for (const char* ext : {".png", ".svg"}) {
      const fs::path p = dir_ / "report" / (std::string(stem) + ext);
      ASSERT_TRUE(fs::exists(p)) << p;
      EXPECT_GT(fs::file_size(p), 500u) << p;
    }
    const std::string png = koi::read_file((dir_ / "report" / (std::string(stem) + ".png")).string());
    EXPECT_EQ(png.substr(1, 3), "PNG") << stem;
  }
  EXPECT_FALSE(fs::exists(dir_ / "report" / "bout_b2_vorticity.png"));  // b2 has no snapshots
}

TEST_F(SyntheticRun, ShowsTheKnownMetrics) {
  // b1 and b2: offset (0.03, −0.04) L → RMS distance 0.05 L; heading +5° at the end; speed × 1.1.
  // Tolerances: linear interpolation of the curved tracked path between frames 1/31 T apart
  // errs by ≤ h² y''/8 ≈ 2e-5 L; the page prints 4 significant digits.
  const auto rms = numbers_after(html_, "RMS distance between the c.m. trajectories: <b>");
  const auto heading = numbers_after(html_, "final heading error: <b>");
  const auto speed = numbers_after(html_, ", error <b>");
  ASSERT_EQ(rms.size(), 2u);
  ASSERT_EQ(heading.size(), 2u);
  ASSERT_EQ(speed.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(rms[i], 0.05, 1e-4);
    EXPECT_NEAR(heading[i], 5.0, 1e-3);
    EXPECT_NEAR(speed[i], 10.0, 1e-2);
  }
  // The tracked turning of b1 is atan2(0.32, 0.30) = 46.85°.
  const auto turning = numbers_after(html_, "turning angle: tracked ");
  ASSERT_EQ(turning.size(), 2u);
  EXPECT_NEAR(turning[0], std::atan2(0.32, 0.30) * 180 / std::numbers::pi, 0.01);
  EXPECT_NEAR(turning[1], -std::atan2(0.12, 0.20) * 180 / std::numbers::pi, 0.01);
}

TEST_F(SyntheticRun, ShowsParametersWithIntervalsAndResidual) {
  // A_max = 0.175 ± 1.96 × 0.004 → 0.16716 … 0.18284.
  EXPECT_NE(html_.find("0.16716 … 0.18284"), std::string::npos);
  EXPECT_EQ(count(html_, "RMS residual 0.0042 L"), 3u);  // b2 has it as residuals.rms_L
  EXPECT_EQ(count(html_, " s – 3.14 s of the video"), 1u);  // b2's window_s
  EXPECT_NE(html_.find(">lambda_L<"), std::string::npos);
  EXPECT_NE(html_.find("mode <b>HT</b>"), std::string::npos);
  EXPECT_NE(html_.find("mode <b>MT</b>"), std::string::npos);
  // A parameter held fixed by the fit has no interval.
  EXPECT_NE(html_.find("<td class=\"l\">ramp_T</td><td>0.3</td><td>fixed</td><td>n/a</td>"), std::string::npos);
  // The fit's status and its reasons beside its numbers (b2's fit is suspect; the others carry
  // no status, as fits written before it).
  EXPECT_EQ(count(html_, "Fit status: <b>suspect</b>: A_max_L on its bound; T 0.35 s but the tail oscillates with period 0.3 s."),
            1u);
  EXPECT_EQ(count(html_, "Fit status:"), 1u);
  // Simulation results one object down are listed too.
  EXPECT_NE(html_.find(">last_cycle.C_P</td><td>0.014<"), std::string::npos);
}

TEST_F(SyntheticRun, ProvenanceAndDemoNote) {
  EXPECT_NE(html_.find("id=\"demo-note\""), std::string::npos);
  EXPECT_NE(html_.find("koi run fish.avi --fps 100 -o run"), std::string::npos);
  EXPECT_NE(html_.find(std::string(64, 'a')), std::string::npos);
  EXPECT_NE(html_.find("64 cells per body length"), std::string::npos);
  EXPECT_NE(html_.find("12.5 s"), std::string::npos);
  EXPECT_NE(html_.find("not used (still water"), std::string::npos);
  EXPECT_NE(html_.find(">stages<"), std::string::npos);  // other run settings are listed too
}

// run.json keeps the flow in the fit's world axes (y up; app/cmd_run.cpp flips the flag's y); the
// page gives it back as the flag was typed: `koi run ... --flow-velocity 0.1 -0.02` (water moving
// right and up the image) is stored as [0.1, 0.02].
TEST(ReportProvenance, FlowVelocityIsShownAsTheFlagWasGiven) {
  const fs::path d = temp_dir("flow");
  synth::write_run(d.string());
  nlohmann::json run = nlohmann::json::parse(koi::read_file((d / "run.json").string()));
  run["flow_velocity_m_s"] = {0.1, 0.02};
  koi::write_file_atomic((d / "run.json").string(), run.dump(2));
  const std::string html = koi::read_file(build_report(d.string()).html_path);
  EXPECT_NE(html.find("used: --flow-velocity 0.1 -0.02 (m/s, image axes: x right, y down)"), std::string::npos);
  fs::remove_all(d);
}

TEST_F(SyntheticRun, ReportsWhatIsMissing) {
  EXPECT_NE(html_.find("b3</td><td class=\"l\">cruise</td><td class=\"l\" colspan=\"7\">no comparison: not simulated"),
            std::string::npos);
  EXPECT_NE(html_.find("koi run failed on this bout:</b> error: solver diverged; stage: simulate"), std::string::npos);
  EXPECT_NE(html_.find((dir_ / "bouts" / "b2" / "sim" / "midlines.json").string()), std::string::npos);
  bool listed = false;
  for (const auto& m : summary_.missing) listed |= m.find("b3") != std::string::npos && m.find("timeseries.csv") != std::string::npos;
  EXPECT_TRUE(listed);
}

TEST_F(SyntheticRun, VorticitySnapshotsInPhaseOrder) {
  const std::string svg = koi::read_file((dir_ / "report" / "bout_b1_vorticity.svg").string());
  const size_t a = svg.find(">t = 0.30 T<"), b = svg.find(">t = 0.75 T<"), c = svg.find(">t = 1.500 T<");
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(c, std::string::npos);
  EXPECT_LT(a, b);
  EXPECT_LT(b, c);
  EXPECT_EQ(count(svg, "href=\"data:image/png;base64,"), 3u);
}

TEST_F(SyntheticRun, AcrossBoutsHaveRSquared) {
  // Two compared bouts with different turning angles: R² about y = x is defined.
  const std::string svg = koi::read_file((dir_ / "report" / "across_turning.svg").string());
  EXPECT_NE(svg.find("R² about y = x: "), std::string::npos);
  EXPECT_EQ(svg.find("R² about y = x: n/a"), std::string::npos);
  EXPECT_NE(svg.find(">MT bouts<"), std::string::npos);
  EXPECT_NE(svg.find(">HT bouts<"), std::string::npos);
  EXPECT_NE(svg.find("<polygon"), std::string::npos);  // HT triangles
  EXPECT_NE(svg.find("<circle"), std::string::npos);   // MT circles
}

TEST_F(SyntheticRun, OutputOptionAndRerunAreStable) {
  const fs::path other = dir_ / "elsewhere.html";
  ReportOptions o;
  o.html_path = other.string();
  const ReportSummary s = build_report(dir_.string(), o);
  EXPECT_EQ(s.figures, synth::kFiguresTotal);
  const std::string html = koi::read_file(other.string());
  EXPECT_NE(html.find("href=\"report/bout_b1_speed.png\""), std::string::npos);
  for (const auto& e : fs::directory_iterator(dir_ / "report"))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << "leftover temp file " << e.path();
}

TEST(ReportErrors, NotARunFolder) {
  const fs::path d = temp_dir("empty");
  const std::string m = message_of([&] { build_report(d.string()); });
  EXPECT_NE(m.find(d.string() + ": not a koi run folder"), std::string::npos) << m;
  EXPECT_NE(message_of([&] { build_report((d / "nope").string()); }).find("not a folder"), std::string::npos);
  EXPECT_FALSE(fs::exists(d / "report.html"));
  fs::remove_all(d);
}

TEST(ReportErrors, MalformedFilesNameTheFileAndKeepTheOldReport) {
  const fs::path d = temp_dir("malformed");
  synth::write_run(d.string());
  build_report(d.string());
  const std::string before = koi::read_file((d / "report.html").string());
  const fs::path csv = d / "bouts" / "b1" / "tracked.csv";
  std::ofstream(csv, std::ios::app) << "1.0,abc,0,0,0,0,0,0\n";
  std::string m = message_of([&] { build_report(d.string()); });
  EXPECT_NE(m.find(csv.string() + ": line"), std::string::npos) << m;
  EXPECT_NE(m.find("x_m is not a number"), std::string::npos) << m;
  EXPECT_EQ(koi::read_file((d / "report.html").string()), before);

  std::ofstream(d / "run.json") << "{\"koi_version\": ";
  m = message_of([&] { build_report(d.string()); });
  EXPECT_NE(m.find((d / "run.json").string() + ": malformed JSON"), std::string::npos) << m;
  fs::remove_all(d);
}

TEST(ReportErrors, RunWithoutBoutsStillReports) {
  const fs::path d = temp_dir("nobouts");
  koi::write_file_atomic((d / "run.json").string(), "{\"koi_version\": \"0.1.0\", \"demo\": false}");
  const ReportSummary s = build_report(d.string());
  EXPECT_EQ(s.bouts, 0);
  EXPECT_EQ(s.figures, 0);
  const std::string html = koi::read_file(s.html_path);
  EXPECT_NE(html.find("Missing pieces"), std::string::npos);
  EXPECT_NE(html.find("tracking/midlines.json"), std::string::npos);
  EXPECT_EQ(html.find("demo-note"), std::string::npos);
  fs::remove_all(d);
}
