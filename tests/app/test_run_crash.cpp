// `koi run VIDEO -o DIR` killed with SIGKILL at many moments, and run again each time with the same
// command, must leave what an uninterrupted run leaves, byte for byte: the tracked midlines, the fit,
// the start state, the simulation's rows and snapshots, the figures and the report (issue 18: a
// kill loses nothing). Wall times, the report's "written" minute and the checkpoint (which holds
// the wall time spent so far) are the only differences allowed. The moments: right after each
// stage's output appeared, while any atomic write's temporary file exists, after a new simulation
// checkpoint, and ten random delays (fixed seed) spread over the uninterrupted run's wall time.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <regex>
#include <string>

#include <sys/stat.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../common/kill_and_rerun.hpp"

namespace {
namespace fs = std::filesystem;
using json = nlohmann::json;
using koi::test::slurp;

// What two uninterrupted runs share: each file of the folder, the wall times taken out.
std::map<std::string, std::string> comparable_folder(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).string();
    if (e.path().filename() == "checkpoint.bin") continue;
    std::string text = slurp(e.path());
    if (e.path().filename() == "result.json") {
      json j = json::parse(text);
      j.erase("wall_s");
      j.erase("wall_s_per_T");
      text = j.dump(1);
    } else if (e.path().filename() == "run.json") {
      json j = json::parse(text);
      j.erase("wall_time_s");
      text = j.dump(1);
    } else if (e.path().filename() == "report.html") {
      text = std::regex_replace(text, std::regex("written [0-9-]+ [0-9:]+ UTC"), "written");
      // The result table's rows end in an uncertainty cell, empty for these.
      text = std::regex_replace(text, std::regex("<tr><td class=\"l\">wall_s(_per_T)?</td><td>[^<]*</td><td class=\"l\"></td></tr>"), "");
      text = std::regex_replace(text, std::regex("<tr><td class=\"l\">wall time</td><td class=\"l\">[^<]*</td></tr>"), "");
    }
    files[rel] = text;
  }
  return files;
}

ino_t inode_of(const fs::path& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 ? st.st_ino : 0;
}

TEST(RunCrash, KilledRunsResumeToTheUninterruptedFolder) {
  // One thread: the simulation's sums then do not depend on how OpenMP splits them, so two runs
  // agree digit for digit (koi run has no --threads; the children inherit this).
  ::setenv("OMP_NUM_THREADS", "1", 1);
  const fs::path work = fs::temp_directory_path() / ("koi_run_crash_" + std::to_string(::getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  const std::string clip = (work / "clip.avi").string();
  {
    koi::test::KoiCommand render{{"render", std::string(KOI_SOURCE_DIR) + "/data/cases/ht.json", "--speed", "1"}};
    // render takes its output with -o, as the other commands take their folder.
    ASSERT_EQ(render.run_to_end(clip, work / "render.log"), 0) << slurp(work / "render.log");
  }
  const koi::test::KoiCommand run{{"run", clip, "--pixels-per-metre", "4000", "--cells-per-length", "32"}};
  // Both runs write to the same path: the files name their sources by it.
  const fs::path dir = work / "run", ref = work / "uninterrupted";
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run.run_to_end(dir, work / "ref.log"), 0) << slurp(work / "ref.log");
  const double ref_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  fs::rename(dir, ref);

  const fs::path log = work / "killed.log";
  const fs::path bout = dir / "bouts" / "bout00";
  int landed = 0, tried = 0;
  auto kill_when = [&](const std::function<bool(double)>& due) {
    ++tried;
    landed += koi::test::kill_when(run, dir, log, due);
  };
  kill_when([&](double) { return fs::exists(dir / "tracking" / "midlines.json"); });
  kill_when([&](double) { return koi::test::temp_files_below(dir); });
  kill_when([&](double) { return fs::exists(bout / "fit.json"); });
  kill_when([&](double) { return fs::exists(bout / "sim" / "checkpoint.bin"); });
  {
    ino_t last = inode_of(bout / "sim" / "checkpoint.bin");
    kill_when([&](double) {
      const ino_t now = inode_of(bout / "sim" / "checkpoint.bin");
      return now != 0 && now != last;
    });
  }
  kill_when([&](double) { return koi::test::temp_files_below(bout / "sim"); });
  const int targeted_landed = landed;
  // Random moments: each rerun first skips what is finished, so delays up to a tenth of the whole
  // run keep most kills inside the run while reaching every stage over ten of them.
  std::mt19937 rng(18);
  std::uniform_real_distribution<double> delay_s(0.02, std::max(0.1, 0.1 * ref_wall_s));
  int random_landed = 0;
  for (int k = 0; k < 10; ++k) {
    const double d = delay_s(rng);
    random_landed += koi::test::kill_when(run, dir, log, [&](double t) { return t >= d; });
  }
  std::printf("kills that found the run running: %d of %d at stages, %d of 10 at random delays (reference run %.1f s)\n",
              targeted_landed, tried, random_landed, ref_wall_s);
  EXPECT_EQ(targeted_landed, tried) << "a stage's kill came after the run had finished";
  EXPECT_GE(random_landed, 5) << "most random kills came after the run had finished (reference run " << ref_wall_s << " s)";

  ASSERT_EQ(run.run_to_end(dir, work / "last.log"), 0) << slurp(work / "last.log");
  const auto want = comparable_folder(ref), got = comparable_folder(dir);
  for (const auto& [name, text] : want) {
    const auto it = got.find(name);
    if (it == got.end()) ADD_FAILURE() << name << " is missing after the kills";
    else EXPECT_TRUE(it->second == text) << name << " differs from the uninterrupted run's";
  }
  for (const auto& [name, text] : got)
    if (!want.count(name)) ADD_FAILURE() << name << " was left by the killed runs (not in the uninterrupted run)";
  EXPECT_FALSE(koi::test::temp_files_below(dir)) << "a killed write's temporary file was left behind";
  if (!HasFailure()) fs::remove_all(work);
}

}  // namespace
