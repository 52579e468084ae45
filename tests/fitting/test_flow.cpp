// A fish holding station in a flume (FitOptions::flow_velocity_m_s, koi fit --flow-velocity):
// a synthetic cruise whose body stays put while the water flows past at a known speed, so that
// its speed through the water is exactly the flow's; and the shared flume zebrafish (skipped
// when ../shared/data/real is absent).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <sstream>

#include "koi/fitting.hpp"
#include "synth.hpp"

namespace {
using namespace koi;
namespace fs = std::filesystem;

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const fit::FitError& e) {
    return e.what();
  }
  return "";
}

bool has_warning(const fit::FitResult& r, const std::string& what) {
  for (const auto& w : r.warnings)
    if (w.find(what) != std::string::npos) return true;
  return false;
}

// Mean of the c.m. velocity over the frames, in m/s.
Vec2 mean_velocity_m_s(const fit::FitResult& r) {
  Vec2 sum(0, 0);
  int n = 0;
  for (std::size_t f = 0; f < r.body.velocity_L_per_s.size(); ++f)
    if (std::isfinite(r.body.velocity_L_per_s[f].x())) sum += r.body.velocity_L_per_s[f], ++n;
  return sum * (r.length_m / n);
}

class StationHolding : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = test::temp_dir("flow");
    test::Synth s;
    s.c = test::paper_case("mt");
    s.c.kinematics.burst_envelope.kind = BurstEnvelope::Kind::cruise;
    // Three whole periods with the c.m. fixed (DeformingBody's frame): over the ground the fish
    // goes nowhere, heading 0.7 rad into the current.
    s.start_T = 0.0;
    s.end_T = 3.0;
    s.speed_L_per_T = 0.0;
    L_m = s.c.length_m;
    heading = Vec2(std::cos(s.heading_rad), std::sin(s.heading_rad));
    write_midlines_csv(test::synth_midlines(s), dir + "/station.csv");
    rec = fit::read_recording(dir + "/station.csv");
  }
  void TearDown() override { fs::remove_all(dir); }
  std::string dir;
  double L_m = 0.0;
  Vec2 heading;
  fit::Recording rec;
  const double U_m_s = 0.1;  // 1.8 L/s for the paper's 5.56 cm koi
};

TEST_F(StationHolding, ItsSpeedThroughTheWaterIsTheFlows) {
  fit::FitOptions still;
  still.mode = "cruise";
  const fit::FitResult ground = fit::fit_recording(rec, still);
  EXPECT_TRUE(ground.holds_station);
  EXPECT_TRUE(has_warning(ground, "--flow-velocity")) << "the fit asks for the flow";
  EXPECT_LT(ground.body.mean_speed_L_per_s, 0.05 * U_m_s / L_m) << "over the ground it hardly moves";

  fit::FitOptions flume = still;
  flume.flow_velocity_m_s = -U_m_s * heading;  // the water comes at the fish's snout
  const fit::FitResult water = fit::fit_recording(rec, flume);
  EXPECT_FALSE(water.holds_station);
  EXPECT_FALSE(has_warning(water, "holds station"));
  EXPECT_FALSE(has_warning(water, "tail first"));
  // Through the water it swims head first at the flow's speed: the mean velocity is U along the
  // heading (the body's own wobble averages out over whole periods), and so is the speed.
  const Vec2 v = mean_velocity_m_s(water);
  EXPECT_NEAR(v.x(), U_m_s * heading.x(), 0.005 * U_m_s);
  EXPECT_NEAR(v.y(), U_m_s * heading.y(), 0.005 * U_m_s);
  EXPECT_NEAR(water.body.mean_speed_L_per_s * water.length_m, U_m_s, 0.01 * U_m_s);
  EXPECT_NEAR(water.body.net_displacement_L * water.length_m, U_m_s * (rec.time_s.back() - rec.time_s.front()),
              0.01 * U_m_s * (rec.time_s.back() - rec.time_s.front()));
  // Eq. (1) is fitted in each frame's free placement: the flow leaves its parameters alone.
  for (const char* name : {"A_max_L", "lambda_L", "T_s", "phi0_rad", "X0_L", "length_scale"})
    EXPECT_NEAR(water.find(name)->value, ground.find(name)->value, 1e-6 * std::abs(ground.find(name)->value) + 1e-9)
        << name;
  // Recorded: in the fit (world axes) and the case's provenance.
  const nlohmann::json j = fit::fit_json(water);
  EXPECT_DOUBLE_EQ(j["flow_velocity_m_s"][0].get<double>(), flume.flow_velocity_m_s->x());
  EXPECT_DOUBLE_EQ(j["flow_velocity_m_s"][1].get<double>(), flume.flow_velocity_m_s->y());
  EXPECT_EQ(j["whole_body"]["relative_to"], "water");
  EXPECT_TRUE(fit::fit_json(ground)["flow_velocity_m_s"].is_null());
  EXPECT_EQ(fit::fit_json(ground)["whole_body"]["relative_to"], "ground");
  EXPECT_TRUE(fit::to_case(water).provenance["flow_velocity_m_s"].is_array());

  // The flow's sign reversed: the fish would swim tail first through the water.
  flume.flow_velocity_m_s = U_m_s * heading;
  EXPECT_TRUE(has_warning(fit::fit_recording(rec, flume), "tail first"));
}

TEST_F(StationHolding, ABatchManifestCarriesTheFlowPerEntry) {
  // The manifest takes image axes, as koi fit's flag: y down, so the world's (x, y) is (x, -y).
  const Vec2 flow = -U_m_s * heading;
  std::ofstream(dir + "/bouts.json") << std::setprecision(17) << "[{\"bout\": \"flume\", \"input\": \"station.csv\", \"mode\": \"cruise\", "
                                        "\"flow_velocity_m_s\": [" << flow.x() << ", " << -flow.y() << "]},"
                                     << " {\"bout\": \"still\", \"input\": \"station.csv\", \"mode\": \"cruise\"}]";
  fit::BatchOptions o;
  o.out_dir = dir + "/out";
  o.threads = 1;
  fit::run_batch(fit::read_manifest(dir + "/bouts.json"), o);
  std::ifstream in(o.out_dir + "/summary.csv");
  std::string header, line;
  std::getline(in, header);
  std::map<std::string, std::vector<std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> cells;
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (line.back() == ',') cells.push_back("");
    rows[cells[0]] = cells;
  }
  ASSERT_EQ(rows.size(), 2u);
  const int speed_col = 14, flow_col = 19;  // mean_speed_L_per_s, flow_speed_m_s
  ASSERT_EQ(rows["flume"].size(), 20u);
  EXPECT_NEAR(std::stod(rows["flume"][flow_col]), U_m_s, 1e-6);
  EXPECT_EQ(rows["still"][flow_col], "");
  EXPECT_NEAR(std::stod(rows["flume"][speed_col]) * L_m, U_m_s, 0.02 * U_m_s);
  EXPECT_LT(std::stod(rows["still"][speed_col]) * L_m, 0.05 * U_m_s);
  const auto f = nlohmann::json::parse(read_file(o.out_dir + "/flume.fit.json"))["fit"]["flow_velocity_m_s"];
  EXPECT_NEAR(f[1].get<double>(), flow.y(), 1e-12) << "image y down became world y up";
}

TEST_F(StationHolding, BadFlowsAreRefusedInOneLine) {
  const double nan = std::nan("");
  for (const Vec2& v : {Vec2(nan, 0.0), Vec2(0.0, INFINITY), Vec2(12.0, 0.0)}) {
    const std::string e = error_of([&] { fit::check_flow_velocity(v, "--flow-velocity"); });
    EXPECT_EQ(e.rfind("--flow-velocity: ", 0), 0u) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  EXPECT_EQ(error_of([] { fit::check_flow_velocity(Vec2(-0.3, 0.2), "x"); }), "") << "a direction, not a bad sign";
  std::ofstream(dir + "/bad.json") << "[{\"input\": \"station.csv\", \"flow_velocity_m_s\": [0.1]}]";
  EXPECT_NE(error_of([&] { fit::read_manifest(dir + "/bad.json"); }).find("bad.json: entry 0: \"flow_velocity_m_s\""),
            std::string::npos);
  std::ofstream(dir + "/fast.json") << "[{\"input\": \"station.csv\", \"flow_velocity_m_s\": [0, 50]}]";
  EXPECT_NE(error_of([&] { fit::read_manifest(dir + "/fast.json"); }).find("faster than any flume"), std::string::npos);
  // Pixels without a scale: no metres to put the flow in.
  fit::Recording px = rec;
  px.metres_per_unit = 0.0;
  px.unit = "px";
  fit::FitOptions o;
  o.mode = "cruise";
  o.flow_velocity_m_s = Vec2(0.1, 0.0);
  EXPECT_NE(error_of([&] { fit::fit_recording(px, o); }).find("--flow-velocity needs the body length in metres"),
            std::string::npos);
}

// The adult zebrafish in the flow tank (50 fps SLEAP CSV, 060 rpm): over the ground it holds
// station, and the fit says so and asks for the flow; with a flow it swims through the water.
TEST(TrackerFiles, FlumeZebrafishHoldsStationUntilTheFlowIsGiven) {
  const std::string path = std::string(KOI_SHARED_DATA_DIR) + "/trackers/zebrafish_flume_060rpm.analysis.csv";
  if (!fs::exists(path)) GTEST_SKIP() << path << " not found (real data are not in the repository)";
  fit::ReadOptions ro;
  ro.fps = 50;
  ro.parts = {"snout", "hyoid", "pelvic_fin_base", "anus", "peduncle", "dorsal_caudal"};
  const fit::Recording rec = fit::read_recording(path, ro);
  fit::FitOptions o;
  o.mode = "cruise";
  o.length_m = 0.03;  // an adult zebrafish; the file has no scale
  const fit::FitResult ground = fit::fit_recording(rec, o);
  EXPECT_TRUE(ground.holds_station);
  EXPECT_TRUE(has_warning(ground, "--flow-velocity"));
  // The water flows against the fish's mean heading at 0.1 m/s (3.3 L/s).
  Vec2 h(0, 0);
  for (double a : ground.body.heading_rad)
    if (std::isfinite(a)) h += Vec2(std::cos(a), std::sin(a));
  o.flow_velocity_m_s = -0.1 * h.normalized();
  const fit::FitResult water = fit::fit_recording(rec, o);
  EXPECT_FALSE(water.holds_station);
  EXPECT_FALSE(has_warning(water, "tail first"));
  // Its speed through the water is the flow's, give or take its own speed over the ground.
  const double ground_speed = ground.body.mean_speed_L_per_s, U_L = 0.1 / water.length_m;
  EXPECT_NEAR(water.body.mean_speed_L_per_s, U_L, ground_speed) << "ground speed " << ground_speed << " L/s";
  for (const char* name : {"A_max_L", "lambda_L", "T_s"})
    EXPECT_NEAR(water.find(name)->value, ground.find(name)->value, 1e-6 * ground.find(name)->value) << name;
}

// A steady cruise whose tail the tracker loses for 1.5 T (a caudal fin out of view): frames where
// the tail is not seen are no coast, so the record stays one cruise bout.
TEST(FlumeSegmentation, FramesWithoutTheTailAreNoCoast) {
  const std::string dir = test::temp_dir("unseen");
  test::Synth s;
  s.c = test::paper_case("mt");
  s.c.kinematics.burst_envelope.kind = BurstEnvelope::Kind::cruise;
  s.start_T = 0.0;
  s.end_T = 6.0;
  write_midlines_csv(test::synth_midlines(s), dir + "/cruise.csv");
  fit::Recording rec = fit::read_recording(dir + "/cruise.csv");
  fs::remove_all(dir);
  const double T = s.c.kinematics.T_s, t0 = rec.time_s.front();
  for (std::size_t f = 0; f < rec.points.size(); ++f)
    if (rec.time_s[f] - t0 > 2.0 * T && rec.time_s[f] - t0 < 3.5 * T)
      for (std::size_t i = 17; i < rec.points[f].size(); ++i) rec.points[f][i] = Vec2(NAN, NAN);  // X >= 0.85 L
  const fit::FitResult r = fit::fit_recording(rec);
  EXPECT_EQ(r.segmentation.mode, "cruise");
  EXPECT_EQ(r.mode, "cruise");
  EXPECT_NEAR(r.find("T_s")->value, T, 0.01 * T);
}

// The flume zebrafish's uneven beat (SLEAP CSV, 50 fps) without --mode: the 030 rpm record is one
// cruise at its beat; the 060 rpm record's tail is lost for 1.26 s, which the fit says it cannot
// tell from a coast.
TEST(TrackerFiles, FlumeZebrafishCruisesWithoutModeCruise) {
  const std::string root = std::string(KOI_SHARED_DATA_DIR) + "/trackers/";
  if (!fs::exists(root + "zebrafish_flume_030rpm.analysis.csv")) GTEST_SKIP() << root << " not found (real data are not in the repository)";
  fit::ReadOptions ro;
  ro.fps = 50;
  ro.parts = {"snout", "hyoid", "pelvic_fin_base", "anus", "peduncle"};
  const fit::FitResult r030 = fit::fit_recording(fit::read_recording(root + "zebrafish_flume_030rpm.analysis.csv", ro));
  EXPECT_EQ(r030.mode, "cruise");
  EXPECT_EQ(r030.status, "ok");
  EXPECT_GT(r030.find("T_s")->value, 0.16);
  EXPECT_LT(r030.find("T_s")->value, 0.19);
  ro.parts.push_back("dorsal_caudal");
  const fit::FitResult r060 = fit::fit_recording(fit::read_recording(root + "zebrafish_flume_060rpm.analysis.csv", ro));
  EXPECT_NE(r060.mode, "cruise");
  EXPECT_TRUE(has_warning(r060, "cannot be told from a coast")) << "the ambiguity is said";
  EXPECT_TRUE(has_warning(r060, "--mode cruise"));
}

}  // namespace
