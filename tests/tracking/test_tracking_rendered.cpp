// Accuracy against videos with known truth (issue 3, "Done when"): rendered at test time by
// koi_render with noise, blur, uneven light, specks and dark corners, MJPEG-encoded like a real
// camera file, then tracked from the file. Body length 0.0556 m at 4000 px/m = 222 px, so the
// bounds are 1.1 px (median midline error, 0.5 % L) and 3.3 px (tail tip, 1.5 % L).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <unistd.h>

#include <gtest/gtest.h>

#include "koi/formats.hpp"
#include "koi/render.hpp"
#include "koi/tracking.hpp"

namespace fs = std::filesystem;

namespace {

struct Errors {
  double median_point_L = 0, median_tail_L = 0, max_tail_L = 0;
  // The same comparison in metres (each module's own px → m: the renderer's truth and the
  // tracker's output), and the tracked midline's length in metres against the case's length_m.
  double median_point_m_L = 0, median_length_error_L = 0;
  int flips = 0, frames = 0, tracked = 0;
};

koi::Case paper_case(const std::string& name) {
  return koi::read_case(std::string(KOI_SOURCE_DIR) + "/data/cases/" + name + ".json");
}

koi::RenderOptions realistic() {
  koi::RenderOptions o;
  o.noise_sigma = 0.02;
  o.blur_px = 1.0;
  o.uneven_light = 0.3;
  o.specks = 60;
  o.dark_corners = 0.6;
  o.seed = 7;
  return o;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

Errors track_and_compare(const std::string& name, const koi::Case& c, const koi::Trajectory& traj,
                         const koi::RenderOptions& o) {
  fs::path dir = fs::temp_directory_path() / ("koi_tracking_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string video = (dir / "fish.avi").string();
  koi::RenderResult r = koi::render_video(c, traj, o, video);
  koi::tracking::TrackOptions opt;
  opt.pixels_per_metre = o.pixels_per_metre;
  koi::MidlineSet m = koi::tracking::track(video, opt);
  fs::remove_all(dir);

  const double L_px = c.length_m * o.pixels_per_metre;
  Errors e;
  e.frames = static_cast<int>(m.frames.size());
  EXPECT_EQ(m.frames.size(), r.truth.frames.size());
  std::vector<double> point_err, tail_err, point_err_m, length_err;
  for (std::size_t k = 0; k < std::min(m.frames.size(), r.truth.frames.size()); ++k) {
    const auto& f = m.frames[k];
    const auto& t = r.truth.frames[k];
    if (!f.ok()) continue;
    ++e.tracked;
    EXPECT_EQ(f.points_px.size(), t.points_px.size());
    // Both put pixel centres at integer coordinates (formats.hpp).
    auto truth_px = [&](std::size_t i) -> koi::Vec2 { return t.points_px[i]; };
    const std::size_t n = t.points_px.size();
    double d_same = (f.points_px.front() - truth_px(0)).norm();
    double d_flip = (f.points_px.front() - truth_px(n - 1)).norm();
    if (d_flip < d_same) {
      ++e.flips;
      continue;
    }
    for (std::size_t i = 0; i < n; ++i) point_err.push_back((f.points_px[i] - truth_px(i)).norm() / L_px);
    tail_err.push_back(point_err.back());
    double length_m = 0;
    for (std::size_t i = 0; i < f.points_m.size(); ++i) {
      point_err_m.push_back((f.points_m[i] - t.points_m[i]).norm() / c.length_m);
      if (i > 0) length_m += (f.points_m[i] - f.points_m[i - 1]).norm();
    }
    length_err.push_back(std::abs(length_m - c.length_m) / c.length_m);
  }
  if (point_err.empty()) return e;
  e.median_point_L = median(point_err);
  e.median_tail_L = median(tail_err);
  e.max_tail_L = *std::max_element(tail_err.begin(), tail_err.end());
  e.median_point_m_L = median(point_err_m);
  e.median_length_error_L = median(length_err);
  std::printf("%-10s frames %d tracked %d flips %d  median point error %.3f %%L (in m: %.3f %%L)  tail tip median %.3f %%L "
              "max %.3f %%L  length error median %.3f %%L\n",
              name.c_str(), e.frames, e.tracked, e.flips, 100 * e.median_point_L, 100 * e.median_point_m_L,
              100 * e.median_tail_L, 100 * e.max_tail_L, 100 * e.median_length_error_L);
  return e;
}

void expect_accurate(const Errors& e) {
  EXPECT_EQ(e.tracked, e.frames);
  EXPECT_EQ(e.flips, 0);
  EXPECT_LT(e.median_point_L, 0.005);   // issue 3: median midline error < 0.5 % of L
  EXPECT_LT(e.median_tail_L, 0.015);    // issue 3: tail-tip error < 1.5 % of L ...
  EXPECT_LT(e.max_tail_L, 0.015);       // ... and in every frame, not only typically
  // In metres the same 0.5 % L bar: the two modules' conversions agree with each other, and a
  // fish of 0.0556 m drawn at 4000 px/m is tracked as 0.0556 m long. The tracked length is a
  // chord sum of 21 points, a little short of the arc where the body bends, and the ends are
  // found to about the point error, so its bar is twice the point bar: 1 % L.
  EXPECT_LT(e.median_point_m_L, 0.005);
  EXPECT_LT(e.median_length_error_L, 0.01);
}

TEST(TrackingRendered, StraightCruise) {
  koi::Case c = paper_case("mt");
  c.kinematics.burst_envelope.kind = koi::BurstEnvelope::Kind::cruise;
  koi::RenderOptions o = realistic();
  o.frames = 48;
  expect_accurate(track_and_compare("straight", c, koi::default_trajectory(o, 0.08, o.frames / o.fps), o));
}

TEST(TrackingRendered, MultipleTailBeatBurst) {
  koi::Case c = paper_case("mt");
  koi::RenderOptions o = realistic();
  o.frames = 64;  // one burst-and-coast cycle, 4 T at 100 fps
  expect_accurate(track_and_compare("mt", c, koi::default_trajectory(o, 0.08, o.frames / o.fps, 0.4), o));
}

TEST(TrackingRendered, HalfTailBeatBurst) {
  koi::Case c = paper_case("ht");
  koi::RenderOptions o = realistic();
  o.frames = 60;
  // Heading left: the head-tail decision must not rely on the fish facing one way.
  expect_accurate(track_and_compare("ht", c, koi::default_trajectory(o, 0.06, o.frames / o.fps, std::numbers::pi), o));
}

TEST(TrackingRendered, SharpCTurn) {
  koi::Case c = paper_case("mt");
  // A strong static bend (d0) and a fast turn of the path: the body curls into a C.
  c.kinematics.bend.quadratic_L = 0.6;
  c.kinematics.A_max_L = 0.02;
  koi::RenderOptions o = realistic();
  o.frames = 40;
  expect_accurate(track_and_compare("c-turn", c, koi::default_trajectory(o, 0.05, o.frames / o.fps, 1.0, 4.0), o));
}

TEST(TrackingRendered, LightFishOnDarkWithMedianBackground) {
  koi::Case c = paper_case("mt");
  koi::RenderOptions o = realistic();
  o.light_on_dark = true;
  // A median background needs the fish to move more than its own length over the clip.
  o.width_px = 1280;
  o.height_px = 400;
  o.frames = 64;
  fs::path dir = fs::temp_directory_path() / ("koi_tracking_light_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string video = (dir / "fish.avi").string();
  koi::RenderResult r = koi::render_video(c, koi::default_trajectory(o, 0.25, o.frames / o.fps), o, video);
  koi::tracking::TrackOptions opt;
  opt.pixels_per_metre = o.pixels_per_metre;
  opt.background = koi::tracking::Background::median;
  koi::MidlineSet m = koi::tracking::track(video, opt);
  fs::remove_all(dir);
  EXPECT_EQ(m.meta.value("polarity", ""), "light fish on dark background");
  ASSERT_EQ(m.frames.size(), r.truth.frames.size());
  std::vector<double> err;
  const double L_px = c.length_m * o.pixels_per_metre;
  for (std::size_t k = 0; k < m.frames.size(); ++k) {
    ASSERT_TRUE(m.frames[k].ok()) << m.frames[k].flag;
    for (std::size_t i = 0; i < m.frames[k].points_px.size(); ++i)
      err.push_back((m.frames[k].points_px[i] - r.truth.frames[k].points_px[i]).norm() / L_px);
  }
  EXPECT_LT(median(err), 0.005);
}

}  // namespace
