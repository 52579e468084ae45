// Outputs and options: CSV columns, overlay video, camera offsets (world coordinates), and the
// region-of-interest mask that hides a decoy.
#include <filesystem>
#include <functional>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "koi/formats.hpp"
#include "koi/tracking.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const char* tag) { return koi::tracking::testing::temp_dir("koi_tracking_out", tag); }

// A tapered dark fish, head at (x, y), pointing left, 160 px long.
void draw_fish(cv::Mat& img, double x, double y) {
  std::vector<cv::Point> body;
  for (int side = -1; side <= 1; side += 2)
    for (int i = 0; i <= 40; ++i) {
      int k = side < 0 ? i : 40 - i;
      double s = k / 40.0;
      double w = 11.5 * (1.4845 * std::sqrt(s) - 0.63 * s - 1.758 * s * s + 1.4215 * s * s * s - 0.5075 * s * s * s * s);
      body.emplace_back(cvRound(x + 160 * s), cvRound(y + side * w));
    }
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{body}, cv::Scalar(40), cv::LINE_AA);
}

// Writes frames img_00.png ... drawn by draw(img, i) on a light 400x240 background; returns
// their glob.
std::string write_frames(const fs::path& dir, int frames, const std::function<void(cv::Mat&, int)>& draw) {
  for (int i = 0; i < frames; ++i) {
    cv::Mat img(240, 400, CV_8U, cv::Scalar(220));
    draw(img, i);
    char name[32];
    std::snprintf(name, sizeof name, "img_%02d.png", i);
    cv::imwrite((dir / name).string(), img);
  }
  return (dir / "img_*.png").string();
}

std::string write_sequence(const fs::path& dir, bool decoy, int frames = 6, double x0 = 60, double step = 4) {
  return write_frames(dir, frames, [&](cv::Mat& img, int i) {
    draw_fish(img, x0 + step * i, 80);
    if (decoy) cv::rectangle(img, {40, 170}, {360, 200}, cv::Scalar(30), cv::FILLED);  // a dark bar, bigger
  });
}

koi::tracking::TrackOptions options_30fps() { return koi::tracking::testing::drawn_options(30); }

TEST(TrackingOutputs, CsvOverlayAndCameraOffsets) {
  fs::path dir = temp_dir("csv");
  std::string input = write_sequence(dir, false);
  {
    std::ofstream cam(dir / "camera.csv");
    cam << "frame,x_m,y_m\n";
    for (int i = 0; i < 5; ++i) cam << i << "," << 0.01 * i << ",0.5\n";  // frame 5 has none
  }
  koi::tracking::TrackOptions o;
  o.fps = 30;
  o.pixels_per_metre = 1000;
  o.camera_offsets_path = (dir / "camera.csv").string();
  koi::MidlineSet m = koi::tracking::track(input, o);
  ASSERT_EQ(m.frames.size(), 6u);
  EXPECT_TRUE(m.world_coordinates);
  // Against the drawing, not the tracker's own pixels: frame i shows the snout at
  // (60 + 4 i, 80) px, 160 px of fish behind it, and the camera sits at (0.01 i, 0.5) m. At
  // 1000 px/m with the image's rows pointing down, the snout is at (0.06 + 0.014 i, 0.42) m and
  // the midline is 0.16 m long. Bars: the snout within 1 px (1 mm; measured 0.5 mm, the drawing's
  // own rounding to whole pixels), the length within 1 % (measured +0.54 %: the chord sum of the
  // tracked points against the drawn 160 px).
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(m.frames[i].ok()) << m.frames[i].flag;
    const auto& f = m.frames[i];
    EXPECT_NEAR(f.points_m.front().x(), 0.06 + 0.014 * i, 0.001) << "frame " << i;
    EXPECT_NEAR(f.points_m.front().y(), 0.42, 0.001) << "frame " << i;
    double length_m = 0;
    for (size_t k = 1; k < f.points_m.size(); ++k) length_m += (f.points_m[k] - f.points_m[k - 1]).norm();
    EXPECT_NEAR(length_m, 0.16, 0.01 * 0.16) << "frame " << i;
  }
  EXPECT_EQ(m.frames[5].flag, "no camera offset for this frame");

  std::string csv = (dir / "out.csv").string();
  koi::write_midlines_csv(m, csv);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "frame,time_s,point,x_px,y_px,x_m,y_m,half_width_px,quality,flag");

  std::string overlay = (dir / "check.mp4").string();
  koi::tracking::write_overlay(input, m, overlay);
  cv::VideoCapture cap(overlay);
  ASSERT_TRUE(cap.isOpened());
  EXPECT_EQ(static_cast<int>(cap.get(cv::CAP_PROP_FRAME_COUNT)), 6);
  for (const auto& e : fs::directory_iterator(dir))  // no temporary left behind
    EXPECT_EQ(e.path().filename().string().rfind(".~", 0), std::string::npos) << e.path();
  fs::remove_all(dir);
}

TEST(TrackingOutputs, AutoBackgroundIgnoresAStaticDecoyWithoutAMask) {
  fs::path dir = temp_dir("auto");
  // The fish swims more than its length over the clip, so the brightest sample of each pixel
  // is the background; the bar never moves.
  std::string input = write_sequence(dir, true, 8, 20, 30);
  koi::tracking::TrackOptions o;
  o.fps = 30;
  o.pixels_per_metre = 1000;
  o.background = koi::tracking::Background::automatic;
  koi::MidlineSet m = koi::tracking::track(input, o);
  ASSERT_EQ(m.frames.size(), 8u);
  EXPECT_EQ(m.meta.value("background", ""), "static") << m.meta.value("background_choice", "");
  for (const auto& f : m.frames) {
    ASSERT_TRUE(f.ok()) << f.flag;
    EXPECT_NEAR(f.points_px.front().y(), 80, 2.0);  // the fish, not the bar at y = 185
    EXPECT_NEAR(f.points_px.front().x(), 20 + 30 * f.frame, 2.0);
    EXPECT_NEAR(f.length_m * 1000, 160, 3.0);
  }
  fs::remove_all(dir);
}

// A round arena (--arena x,y,r) restricts the search like a mask and its rim counts as an edge.
TEST(TrackingOutputs, ArenaHidesADecoyOutsideItAndFlagsAFishOnItsRim) {
  fs::path dir = temp_dir("arena");
  const std::string input = write_frames(dir, 6, [](cv::Mat& img, int i) {
    draw_fish(img, 60 + 4 * i, 80);
    cv::rectangle(img, {40, 200}, {360, 230}, cv::Scalar(30), cv::FILLED);  // darker and larger
  });
  koi::tracking::TrackOptions o = options_30fps();
  o.background = koi::tracking::Background::flat;  // keeps the bar, so only the arena can hide it
  koi::MidlineSet without = koi::tracking::track(input, o);
  EXPECT_GT(std::abs(without.frames[0].points_px.front().y() - 80), 20.0);  // the bar wins
  // The fish spans x = 60..260 over the clip, within 90 px of (150, 80); the bar is 120 px away.
  o.arena_x_px = 150, o.arena_y_px = 80, o.arena_radius_px = 100;
  koi::MidlineSet with = koi::tracking::track(input, o);
  ASSERT_EQ(with.frames.size(), 6u);
  EXPECT_EQ(with.meta["arena_px"].value("radius", 0.0), 100.0);
  for (const auto& f : with.frames) {
    ASSERT_TRUE(f.ok()) << f.flag;
    EXPECT_NEAR(f.points_px.front().y(), 80, 2.0);
    EXPECT_NEAR(f.length_m * 1000, 160, 3.0);
  }
  // A smaller arena cuts through the fish: its frames are flagged, with the points kept.
  o.arena_radius_px = 70;
  koi::MidlineSet cut = koi::tracking::track(input, o);
  ASSERT_EQ(cut.frames.size(), 6u);
  EXPECT_EQ(cut.frames[0].flag, "fish touches the arena edge");
  EXPECT_FALSE(cut.frames[0].points_px.empty());
  o.arena_x_px = 5000;
  EXPECT_THROW(koi::tracking::track(input, o), koi::tracking::TrackingError);  // outside the frame
  fs::remove_all(dir);
}

// A fish that rests in one place for most of the clip, then darts forward (head first, to the
// left, clear of where it rested) while the light dims by 30 % (a stimulus darkening the
// arena): the median of the frames holds the resting fish, the static model's brightest
// sample does not, and the dimmed frames are tracked as well.
TEST(TrackingOutputs, StaticBackgroundKeepsAFishThatRestsAndLightThatDims) {
  fs::path dir = temp_dir("rest");
  const int frames = 10;
  auto head_x = [](int i) { return i < 8 ? 220.0 : 20.0; };
  const std::string input = write_frames(dir, frames, [&](cv::Mat& img, int i) {
    cv::circle(img, {300, 190}, 6, cv::Scalar(90), cv::FILLED);  // a static speck
    draw_fish(img, head_x(i), 80);
    if (i >= 8) img.convertTo(img, CV_8U, 0.7);
  });
  koi::tracking::TrackOptions o = options_30fps();
  o.background = koi::tracking::Background::median;
  koi::MidlineSet median = koi::tracking::track(input, o);
  ASSERT_EQ(median.frames.size(), 10u);
  EXPECT_FALSE(median.frames[0].ok() && std::abs(median.frames[0].length_m * 1000 - 160) < 5)
      << "the median background should have swallowed the resting fish";
  o.background = koi::tracking::Background::static_camera;
  koi::MidlineSet fixed = koi::tracking::track(input, o);
  ASSERT_EQ(fixed.frames.size(), 10u);
  for (const auto& f : fixed.frames) {
    ASSERT_TRUE(f.ok()) << "frame " << f.frame << ": " << f.flag;
    EXPECT_NEAR(f.points_px.front().x(), head_x(f.frame), 2.0) << "frame " << f.frame;
    EXPECT_NEAR(f.points_px.front().y(), 80, 2.0);
    EXPECT_NEAR(f.length_m * 1000, 160, 3.0);
  }
  fs::remove_all(dir);
}

TEST(TrackingOutputs, RegionOfInterestHidesADecoy) {
  fs::path dir = temp_dir("roi");
  std::string input = write_sequence(dir, true);
  koi::tracking::TrackOptions o;
  o.fps = 30;
  o.pixels_per_metre = 1000;
  // The flat background keeps the static bar (the static one would remove it, see below).
  o.background = koi::tracking::Background::flat;
  koi::MidlineSet without = koi::tracking::track(input, o);
  cv::Mat roi(240, 400, CV_8U, cv::Scalar(0));
  cv::rectangle(roi, {0, 0}, {399, 150}, cv::Scalar(255), cv::FILLED);
  o.roi_mask_path = (dir / "roi.png").string();
  cv::imwrite(o.roi_mask_path, roi);
  koi::MidlineSet with = koi::tracking::track(input, o);
  ASSERT_EQ(with.frames.size(), 6u);
  for (const auto& f : with.frames) {
    ASSERT_TRUE(f.ok()) << f.flag;
    EXPECT_NEAR(f.points_px.front().y(), 80, 2.0);  // the fish, not the bar at y = 185
    EXPECT_NEAR(f.length_m * 1000, 160, 3.0);
  }
  // The bar is darker and larger: without the mask it wins in at least the first frame.
  EXPECT_GT(std::abs(without.frames[0].points_px.front().y() - 80), 20.0);
  cv::imwrite(o.roi_mask_path, cv::Mat(10, 10, CV_8U, cv::Scalar(255)));
  EXPECT_THROW(koi::tracking::track(input, o), koi::tracking::TrackingError);  // wrong size
  fs::remove_all(dir);
}

}  // namespace
