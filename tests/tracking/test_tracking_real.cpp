// Real recordings made by others (../shared/data/real/README.md); every test skips when the
// folder is absent. The trout (issue 3): every frame tracked, length CV < 3 %, no head-tail
// flips (the head points left throughout). The larval zebrafish clips (issue 21): frames
// tracked, length CV and flips at the levels measured in docs/tracking.md.
#include <cmath>
#include <filesystem>
#include <numeric>

#include <gtest/gtest.h>

#include "koi/tracking.hpp"

namespace {

const std::string kReal = std::string(KOI_SHARED_DATA_DIR);
const std::string kTrout = kReal + "/trout_silhouette.avi";

struct ClipStats {
  int frames = 0, tracked = 0, flips = 0;
  double mean_length_px = 0, length_cv = 0;
};

// A flip: between two tracked frames at most 10 frames apart, the labels swapped match the
// previous frame's ends better than kept, by more than 0.2 L (summed end distances). The ends
// of a fish move far less than a body length between frames, so only a swapped labelling
// matches the swapped ends better; the margin leaves out a fish curled into a C whose two
// ends nearly touch, where position cannot tell them apart.
ClipStats clip_stats(const koi::MidlineSet& m) {
  ClipStats st;
  st.frames = static_cast<int>(m.frames.size());
  std::vector<double> len;
  const koi::MidlineFrame* prev = nullptr;
  for (const auto& f : m.frames) {
    if (!f.ok()) continue;
    len.push_back(f.length_m * m.pixels_per_metre);
    if (prev && f.frame - prev->frame <= 10) {
      auto d = [](const koi::Vec2& a, const koi::Vec2& b) { return (a - b).norm(); };
      const koi::Vec2 &h = f.points_px.front(), &t = f.points_px.back();
      const koi::Vec2 &ph = prev->points_px.front(), &pt = prev->points_px.back();
      const double L = f.length_m * m.pixels_per_metre;
      if (d(h, pt) + d(t, ph) < d(h, ph) + d(t, pt) - 0.2 * L) ++st.flips;
    }
    prev = &f;
  }
  st.tracked = static_cast<int>(len.size());
  if (len.empty()) return st;
  st.mean_length_px = std::accumulate(len.begin(), len.end(), 0.0) / len.size();
  double var = 0;
  for (double l : len) var += (l - st.mean_length_px) * (l - st.mean_length_px);
  st.length_cv = std::sqrt(var / len.size()) / st.mean_length_px;
  return st;
}

koi::MidlineSet track_real(const std::string& path) {
  koi::tracking::TrackOptions opt;
  opt.fps = 100.0;
  opt.pixels_per_metre = 1000.0;
  return koi::tracking::track(path, opt);
}

TEST(TrackingReal, TroutEveryFrameTrackedSteadyLengthNoFlips) {
  if (!std::filesystem::exists(kTrout)) GTEST_SKIP() << "real recording not found: " << kTrout;
  koi::tracking::TrackOptions opt;
  opt.fps = 100.0;  // the container says 10; the recording was made at 100 fps
  opt.body_length_m = 0.2;
  koi::MidlineSet m = koi::tracking::track(kTrout, opt);
  ASSERT_EQ(m.frames.size(), 57u);
  EXPECT_EQ(m.fps_source, "flag");
  EXPECT_DOUBLE_EQ(m.fps, 100.0);
  std::vector<double> len;
  for (const auto& f : m.frames) {
    EXPECT_TRUE(f.ok()) << "frame " << f.frame << ": " << f.flag;
    if (!f.ok()) continue;
    ASSERT_EQ(f.points_px.size(), 21u);
    // Head points left: the snout is left of the tail tip, in every frame.
    EXPECT_LT(f.points_px.front().x(), f.points_px.back().x()) << "flip at frame " << f.frame;
    len.push_back(f.length_m * m.pixels_per_metre);
  }
  ASSERT_FALSE(len.empty());
  double mean = std::accumulate(len.begin(), len.end(), 0.0) / len.size();
  double var = 0;
  for (double l : len) var += (l - mean) * (l - mean);
  double cv = std::sqrt(var / len.size()) / mean;
  std::printf("trout: mean length %.1f px, CV %.2f %%, background %s\n", mean, 100 * cv,
              m.meta.value("background_choice", std::string()).c_str());
  EXPECT_LT(cv, 0.03);
  EXPECT_NEAR(m.frames[10].time_s, 0.1, 1e-12);
  EXPECT_EQ(clip_stats(m).flips, 0);
}

// The larval clips are regression guards at the levels reached now (docs/tracking.md), not yet
// issue 21's goals (>= 95 % tracked, CV < 5 %): the coloured marks burned in along
// the tail break up a tail that is faint to begin with. The README's body lengths (about 40 and
// 45 px) tell the larva from the dish wall that the flat background used to track.
// A free-swimming larva in a dish: the static background must be chosen (the wall is not the
// fish), and frames tracked, length, CV and flips stay at the measured levels.
void expect_larva_in_dish(const std::string& name, int frames, double min_tracked_fraction, double max_length_px) {
  const std::string path = kReal + "/" + name;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real recording not found: " << path;
  koi::MidlineSet m = track_real(path);
  ClipStats st = clip_stats(m);
  std::printf("%s: %d of %d tracked, length %.1f px, CV %.2f %%, %d flips; %s\n", name.c_str(), st.tracked, st.frames,
              st.mean_length_px, 100 * st.length_cv, st.flips, m.meta.value("background_choice", "").c_str());
  ASSERT_EQ(st.frames, frames);
  EXPECT_EQ(m.meta.value("background", ""), "static");
  EXPECT_GE(st.tracked, min_tracked_fraction * st.frames);
  EXPECT_GT(st.mean_length_px, 35.0);
  EXPECT_LT(st.mean_length_px, max_length_px);
  EXPECT_LT(st.length_cv, 0.13);
  EXPECT_EQ(st.flips, 0);
}

TEST(TrackingReal, LarvaInADishWithALoomingStimulus) { expect_larva_in_dish("larva_dish_looming.mp4", 400, 0.85, 60.0); }

TEST(TrackingReal, LarvaInAPetriDishWithARimAndAPreyDot) { expect_larva_in_dish("larva_dish_prey.mp4", 124, 0.85, 65.0); }

// The head is pinned at the top of the frame, the tail hangs down: the snout must be the upper
// end in every tracked frame. The pinned head is part of the static background, so the midline
// covers the moving body and tail (about 70 of the README's 110 px).
TEST(TrackingReal, HeadFixedLarvaTailOverMovingStripes) {
  const std::string path = kReal + "/larva_headfixed_tail.mp4";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real recording not found: " << path;
  koi::MidlineSet m = track_real(path);
  ClipStats st = clip_stats(m);
  std::printf("head-fixed: %d of %d tracked, length %.1f px, CV %.2f %%, %d flips; %s, polarity %s\n", st.tracked,
              st.frames, st.mean_length_px, 100 * st.length_cv, st.flips,
              m.meta.value("background_choice", "").c_str(), m.meta.value("polarity", "").c_str());
  ASSERT_EQ(st.frames, 400);
  EXPECT_EQ(m.meta.value("polarity", ""), "dark fish on light background");
  EXPECT_GE(st.tracked, 0.95 * st.frames);
  EXPECT_LT(st.length_cv, 0.09);
  EXPECT_EQ(st.flips, 0);
  for (const auto& f : m.frames) {
    if (f.ok()) {
      EXPECT_LT(f.points_px.front().y(), f.points_px.back().y()) << "snout below the tail at frame " << f.frame;
    }
  }
}

}  // namespace
