// Larval zebrafish features (issue 21) on drawn image sequences whose geometry is known: the
// faint fin-fold tail beyond the segmented body, followed along its ridge to where it ends.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "koi/formats.hpp"
#include "koi/tracking.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {

fs::path temp_dir(const char* tag) { return koi::tracking::testing::temp_dir("koi_tracking_larva", tag); }

// A larva pointing left with its snout at (x, y): a trunk of kTrunkPx (3 px half-width behind
// the head, tapering to 1 px) at grey 110, then a fin fold of kFinFoldPx, 1.5 px wide, at grey
// 176 on a background of 210: contrast 0.16, below the segmentation threshold (half the
// trunk's contrast of 0.48) and above the follower's level (half that threshold). Drawn 8x larger and shrunk, so edges are area-weighted.
constexpr double kTrunkPx = 30, kFinFoldPx = 15, kBackground = 210;

void draw_larva(cv::Mat& img, double x, double y) {
  constexpr int S = 8;
  cv::Mat big(img.rows * S, img.cols * S, CV_8U, cv::Scalar(kBackground));
  auto px = [&](double u, double v) { return cv::Point(cvRound((u + 0.5) * S - 0.5), cvRound((v + 0.5) * S - 0.5)); };
  std::vector<cv::Point> trunk, fin;
  for (int side = -1; side <= 1; side += 2)
    for (int i = 0; i <= 30; ++i) {
      double s = kTrunkPx * (side < 0 ? i : 30 - i) / 30.0;
      double w = s < 8 ? 3.0 * std::sqrt(std::max(s, 0.3) / 8.0) : 3.0 - 2.0 * (s - 8) / (kTrunkPx - 8);
      trunk.push_back(px(x + s, y + side * w));
    }
  fin = {px(x + kTrunkPx - 0.5, y - 0.75), px(x + kTrunkPx + kFinFoldPx, y - 0.75),
         px(x + kTrunkPx + kFinFoldPx, y + 0.75), px(x + kTrunkPx - 0.5, y + 0.75)};
  cv::fillPoly(big, std::vector<std::vector<cv::Point>>{fin}, cv::Scalar(176));
  cv::fillPoly(big, std::vector<std::vector<cv::Point>>{trunk}, cv::Scalar(110));
  cv::resize(big, img, img.size(), 0, 0, cv::INTER_AREA);
}

double snout_x(int frame) { return 60 + 5 * frame; }

// Frames of a larva moving right by 5 px per frame (so a static background sees behind it),
// with camera noise (sigma 2 grey levels); `marks` draws in colour on the BGR frame (snout x
// given), as recording software does; returns their glob.
std::string write_larva(const fs::path& dir, int frames, const std::function<void(cv::Mat&, double)>& marks = {}) {
  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (int i = 0; i < frames; ++i) {
    cv::Mat grey(160, 240, CV_8U), img;
    draw_larva(grey, snout_x(i), 80);
    for (int r = 0; r < grey.rows; ++r)
      for (int c = 0; c < grey.cols; ++c)
        grey.at<uchar>(r, c) = cv::saturate_cast<uchar>(grey.at<uchar>(r, c) + noise(rng));
    cv::cvtColor(grey, img, cv::COLOR_GRAY2BGR);
    if (marks) marks(img, snout_x(i));
    char name[32];
    std::snprintf(name, sizeof name, "larva_%02d.png", i);
    cv::imwrite((dir / name).string(), img);
  }
  return (dir / "larva_*.png").string();
}

koi::tracking::TrackOptions options() { return koi::tracking::testing::drawn_options(100); }

// The segmented body ends with the trunk; the midline must go on along the fin fold to its end
// (the drawn 45 px, not the trunk's 30), and the tail length seen must be the fin fold's.
TEST(TrackingLarva, FaintFinFoldIsFollowedAlongItsRidgeToItsEnd) {
  fs::path dir = temp_dir("finfold");
  const int frames = 8;
  koi::MidlineSet m = koi::tracking::track(write_larva(dir, frames), options());
  ASSERT_EQ(m.frames.size(), static_cast<std::size_t>(frames));
  const auto& seen = m.meta.at("tail_seen_px");
  ASSERT_EQ(seen.size(), m.frames.size());
  for (const auto& f : m.frames) {
    ASSERT_TRUE(f.ok()) << "frame " << f.frame << ": " << f.flag;
    const double snout = snout_x(f.frame);
    std::printf("frame %d: length %.2f px, tail seen %.2f px, snout x %.2f, tip x %.2f\n", f.frame,
                f.length_m * 1000, seen[f.frame].get<double>(), f.points_px.front().x(), f.points_px.back().x());
    EXPECT_NEAR(f.points_px.front().x(), snout, 1.5) << "frame " << f.frame;
    // The tip within 3 % of the length, the bound for a visible tail.
    EXPECT_NEAR(f.points_px.back().x(), snout + kTrunkPx + kFinFoldPx, 0.03 * (kTrunkPx + kFinFoldPx));
    EXPECT_NEAR(f.points_px.back().y(), 80, 1.0);
    EXPECT_NEAR(f.length_m * 1000, kTrunkPx + kFinFoldPx, 0.03 * (kTrunkPx + kFinFoldPx));
    // The segmented trunk reaches a little past where its contrast crosses the threshold, so the
    // fin fold seen is somewhat shorter than drawn, never longer.
    EXPECT_GT(seen[f.frame].get<double>(), 0.6 * kFinFoldPx);
    EXPECT_LT(seen[f.frame].get<double>(), kFinFoldPx + 1.5);
  }
  fs::remove_all(dir);
}

// Magenta dots such as a tracker burns in (luma 105: darker than the fin fold) are not the
// fish: the follower crosses a dot with fin fold beyond it (hidden length reported) and stops
// where dots cover the fin fold's end, instead of running along them.
TEST(TrackingLarva, ColouredMarksOnTheFinFoldAreCrossedNotFollowed) {
  const cv::Scalar magenta(255, 0, 255);
  fs::path dir = temp_dir("marks");
  const int frames = 6;
  // One dot 3 px wide in the middle of the fin fold.
  koi::MidlineSet crossed = koi::tracking::track(write_larva(dir, frames, [&](cv::Mat& img, double x) {
    cv::rectangle(img, cv::Point(cvRound(x + kTrunkPx + 6), 79), cv::Point(cvRound(x + kTrunkPx + 8), 81), magenta, cv::FILLED);
  }), options());
  fs::remove_all(dir);
  dir = temp_dir("marks_end");
  // Dots over the fin fold's last 6 px and 6 px beyond its end.
  koi::MidlineSet stopped = koi::tracking::track(write_larva(dir, frames, [&](cv::Mat& img, double x) {
    for (int d = 0; d < 12; d += 3)
      cv::circle(img, cv::Point(cvRound(x + kTrunkPx + kFinFoldPx - 6 + d), 80), 1, magenta, cv::FILLED);
  }), options());
  fs::remove_all(dir);
  ASSERT_EQ(crossed.frames.size(), static_cast<std::size_t>(frames));
  ASSERT_EQ(stopped.frames.size(), static_cast<std::size_t>(frames));
  for (int i = 0; i < frames; ++i) {
    const koi::MidlineFrame &c = crossed.frames[i], &s = stopped.frames[i];
    ASSERT_TRUE(c.ok()) << c.flag;
    ASSERT_TRUE(s.ok()) << s.flag;
    const double hidden = crossed.meta["tail_hidden_px"][i].get<double>();
    std::printf("frame %d: across a dot tip x %.2f (hidden %.2f px); dots at the end: tip x %.2f, seen %.2f px\n", i,
                c.points_px.back().x() - snout_x(i), hidden, s.points_px.back().x() - snout_x(i),
                stopped.meta["tail_seen_px"][i].get<double>());
    EXPECT_NEAR(c.points_px.back().x(), snout_x(i) + kTrunkPx + kFinFoldPx, 0.03 * (kTrunkPx + kFinFoldPx));
    EXPECT_GT(hidden, 2.0);
    EXPECT_LT(hidden, 6.0);
    // The first dot's blurred chroma starts a pixel or so before it.
    EXPECT_NEAR(s.points_px.back().x(), snout_x(i) + kTrunkPx + kFinFoldPx - 6 - 1.5, 1.5);
  }
}

// A head-fixed preparation: the snout pinned at (60, 80), the body swinging about it by up to
// 25 degrees. --head-fixed says so in the output (meta head_fixed, for the later stages) and
// keeps the pinned end as the head.
TEST(TrackingLarva, HeadFixedPreparationIsMarkedAndKeepsThePinnedEndAsHead) {
  fs::path dir = temp_dir("pinned");
  const int frames = 12;
  for (int i = 0; i < frames; ++i) {
    cv::Mat img(160, 240, CV_8U);
    draw_larva(img, 60, 80);
    const double angle_deg = 25.0 * std::sin(2.0 * 3.14159265358979 * i / 6.0);
    cv::warpAffine(img, img, cv::getRotationMatrix2D({60.f, 80.f}, angle_deg, 1.0), img.size(), cv::INTER_LINEAR,
                   cv::BORDER_CONSTANT, cv::Scalar(kBackground));
    char name[32];
    std::snprintf(name, sizeof name, "pinned_%02d.png", i);
    cv::imwrite((dir / name).string(), img);
  }
  koi::tracking::TrackOptions o = options();
  o.background = koi::tracking::Background::flat;  // the pinned snout would be static background
  EXPECT_FALSE(koi::tracking::track((dir / "pinned_*.png").string(), o).meta.at("head_fixed").get<bool>());
  o.head_fixed = true;
  koi::MidlineSet m = koi::tracking::track((dir / "pinned_*.png").string(), o);
  EXPECT_TRUE(m.meta.at("head_fixed").get<bool>());
  ASSERT_EQ(m.frames.size(), static_cast<std::size_t>(frames));
  for (const auto& f : m.frames) {
    ASSERT_TRUE(f.ok()) << "frame " << f.frame << ": " << f.flag;
    EXPECT_NEAR(f.points_px.front().x(), 60, 1.5) << "frame " << f.frame;
    EXPECT_NEAR(f.points_px.front().y(), 80, 1.5) << "frame " << f.frame;
  }
  fs::remove_all(dir);
}

// Two larvae in one arena: koi tracks one fish per video, so it must say so rather than take
// whichever scores better in each frame; an arena around one of them tracks that one.
TEST(TrackingLarva, TwoLarvaeAreRefusedUnlessAnArenaPicksOne) {
  fs::path dir = temp_dir("two");
  const int frames = 10;
  const std::string input = write_larva(dir, frames, [&](cv::Mat& img, double x) {
    cv::Mat grey(img.size(), CV_8U), second;
    cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
    draw_larva(second = cv::Mat(img.size(), CV_8U), 230 - x, 125);  // the second swims the other way, lower
    cv::min(grey, second, grey);
    cv::cvtColor(grey, img, cv::COLOR_GRAY2BGR);
  });
  koi::tracking::TrackOptions o = options();
  try {
    koi::tracking::track(input, o);
    ADD_FAILURE() << "two larvae were tracked as one";
  } catch (const koi::tracking::TrackingError& e) {
    EXPECT_NE(std::string(e.what()).find("more than one fish"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(input), std::string::npos) << e.what();
  }
  o.arena_x_px = 120, o.arena_y_px = 50, o.arena_radius_px = 45;  // the upper one only
  koi::MidlineSet m = koi::tracking::track(input, o);
  ASSERT_EQ(m.frames.size(), static_cast<std::size_t>(frames));
  EXPECT_EQ(m.meta["several_fish"]["with_another_fish_like_object"].get<int>(), 0);
  for (const auto& f : m.frames) {
    if (f.ok()) {
      EXPECT_NEAR(f.points_px.front().y(), 80, 2.0) << "frame " << f.frame;
    }
  }
  fs::remove_all(dir);
}

}  // namespace
