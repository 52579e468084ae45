// Batch refitting: 200 bouts in parallel; a batch stopped midway and re-run loses nothing and
// redoes nothing; failures are recorded with their reason without stopping the rest.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>

#include "synth.hpp"

namespace {
using namespace koi;
namespace fs = std::filesystem;

std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

void batch_survives_interruption(int count) {
  std::string dir = test::temp_dir("batch" + std::to_string(count));
  std::string in = dir + "/in", out = dir + "/out";
  fs::create_directories(in);
  // MT/HT bouts with different amplitudes and periods, 21 points, 25 frames per T.
  nlohmann::json manifest = nlohmann::json::array();
  for (int b = 0; b < count; ++b) {
    test::Synth s;
    s.c = test::paper_case(b % 2 ? "ht" : "mt");
    s.c.kinematics.A_max_L *= 0.8 + 0.2 * b / count;
    s.c.kinematics.T_s *= 0.8 + 0.4 * b / count;
    s.end_T = b % 2 ? 1.4 : 2.2;
    s.fps = 25 / s.c.kinematics.T_s;
    s.seed = b + 1;
    std::string name = "bout" + std::to_string(1000 + b);
    write_midlines_csv(test::synth_midlines(s), in + "/" + name + ".csv");
    manifest.push_back({{"bout", name}, {"input", "in/" + name + ".csv"}});
  }
  // One broken bout: recorded as failed with its reason.
  std::ofstream(in + "/broken.csv") << "t,point,x_mm,y_mm\n";
  manifest.push_back({{"bout", "broken"}, {"input", "in/broken.csv"}});
  write_file_atomic(dir + "/bouts.json", manifest.dump());
  auto jobs = fit::read_manifest(dir + "/bouts.json");
  ASSERT_EQ(jobs.size(), count + 1u);

  fit::BatchOptions o;
  o.out_dir = out;
  o.threads = 2;
  std::atomic<bool> stop{false};
  o.stop = &stop;
  o.progress = [&](int done, int, const std::string&) { if (done >= count / 3) stop = true; };
  auto first = fit::run_batch(jobs, o);
  EXPECT_GT(first.not_started, 0);
  EXPECT_EQ(first.fitted + first.failed + first.not_started, count + 1);
  std::set<std::string> done_first;
  for (const auto& e : fs::directory_iterator(out)) done_first.insert(e.path().filename().string());
  for (const auto& f : done_first) EXPECT_EQ(f.find(".tmp"), std::string::npos) << "no temp files left: " << f;

  // Re-run: only the bouts not done yet are fitted; the first results are untouched.
  auto mtime = fs::last_write_time(out + "/" + *done_first.begin());
  o.stop = nullptr;
  o.progress = nullptr;
  auto second = fit::run_batch(jobs, o);
  EXPECT_EQ(second.skipped, first.fitted + first.failed);
  EXPECT_EQ(second.fitted + second.failed, first.not_started);
  EXPECT_EQ(fs::last_write_time(out + "/" + *done_first.begin()), mtime);
  EXPECT_EQ(first.failed + second.failed, 1);

  auto rows = lines(out + "/summary.csv");
  ASSERT_EQ(rows.size(), count + 2u);
  EXPECT_EQ(rows[0], fit::kSummaryHeader);
  int ok = 0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    std::stringstream ss(rows[i]);
    std::vector<std::string> cells;
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (cells[0] == "broken") {
      EXPECT_EQ(cells[1], "failed") << rows[i];
      EXPECT_NE(rows[i].find("no data rows"), std::string::npos) << rows[i];
      continue;
    }
    ok += cells[1] == "ok";
    EXPECT_EQ(cells[1], "ok") << rows[i];
    EXPECT_TRUE(cells[2] == "MT" || cells[2] == "HT") << rows[i];
  }
  EXPECT_EQ(ok, count) << "bouts that converged";
  // Everything is done now: a third run fits nothing.
  EXPECT_EQ(fit::run_batch(jobs, o).skipped, count + 1);
  o.force = true;
  o.threads = 2;
  std::vector<fit::BoutJob> two(jobs.begin(), jobs.begin() + 2);
  EXPECT_EQ(fit::run_batch(two, o).fitted, 2);
  fs::remove_all(dir);
}

#ifdef KOI_FITTING_HEAVY
TEST(FittingBatch, TwoHundredBoutsSurviveAnInterruptionAndResume) { batch_survives_interruption(200); }
#else
TEST(FittingBatch, TwentyBoutsSurviveAnInterruptionAndResume) { batch_survives_interruption(20); }

TEST(FittingBatch, ManifestErrorsNameTheFile) {
  std::string dir = test::temp_dir("manifest");
  write_file_atomic(dir + "/m.json", "{\"bouts\": 3}");
  try {
    fit::read_manifest(dir + "/m.json");
    FAIL();
  } catch (const fit::FitError& e) {
    EXPECT_NE(std::string(e.what()).find("m.json"), std::string::npos);
  }
  write_file_atomic(dir + "/d.json", "[\"a.csv\", \"sub/a.csv\"]");
  EXPECT_THROW(fit::read_manifest(dir + "/d.json"), fit::FitError);  // duplicate bout name "a"
  fs::remove_all(dir);
}
#endif

}  // namespace

namespace {
// A train of HT bouts (burst 0.75 T, coast 1.25 T, three cycles) in one recording: a batch fits
// every burst as its own bout, each at the true period.
TEST(FittingBatch, EveryBurstOfATrainIsItsOwnBout) {
  test::Synth s;
  s.c = test::paper_case("ht");
  s.start_T = -0.3;
  s.end_T = 5.9;  // bursts start at 0, 2, 4 T
  const std::string dir = test::temp_dir("train");
  fs::create_directories(dir + "/in");
  write_midlines_csv(test::synth_midlines(s), dir + "/in/train.csv");
  fit::BatchOptions o;
  o.out_dir = dir + "/out";
  o.threads = 1;
  auto rep = fit::run_batch(fit::scan_folder(dir + "/in"), o);
  EXPECT_EQ(rep.fitted, 1);
  EXPECT_EQ(rep.later_bouts, 2);
  auto rows = lines(o.out_dir + "/summary.csv");
  ASSERT_EQ(rows.size(), 4u);
  const char* names[] = {"train", "train~b1", "train~b2"};
  for (int k = 0; k < 3; ++k) {
    std::stringstream ss(rows[k + 1]);
    std::vector<std::string> cells;
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    EXPECT_EQ(cells[0], names[k]);
    EXPECT_EQ(cells[1], "ok") << rows[k + 1];
    EXPECT_EQ(cells[2], "HT") << rows[k + 1];
    EXPECT_NEAR(std::stod(cells[7]), s.c.kinematics.T_s, 0.01 * s.c.kinematics.T_s) << rows[k + 1];
  }
  // The first burst only, on request.
  o.out_dir = dir + "/first";
  o.every_bout = false;
  EXPECT_EQ(fit::run_batch(fit::scan_folder(dir + "/in"), o).later_bouts, 0);
  EXPECT_EQ(lines(o.out_dir + "/summary.csv").size(), 2u);
  fs::remove_all(dir);
}
}  // namespace
