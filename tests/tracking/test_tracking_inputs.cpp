// Bad and awkward input (issue 3): corrupt or truncated video, empty folder, no fish, a fish
// leaving the image, image sequences, and the frame-rate rule (the flag wins over the container).
#include <filesystem>
#include <fstream>
#include <cstdio>
#include <unistd.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "koi/tracking.hpp"

namespace fs = std::filesystem;
using koi::tracking::TrackingError;

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    std::string name = "koi_tracking_in_";
    name += tag;
    name += std::to_string(::getpid());
    path = fs::temp_directory_path() / name;
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

// A dark ellipse-ish fish (blunt head on the left, thin tail) on a noisy light background.
cv::Mat fish_frame(cv::Size size, double head_x, double y, unsigned seed, bool with_fish = true) {
  cv::Mat img(size, CV_8U, cv::Scalar(220));
  if (with_fish) {
    std::vector<cv::Point> body;
    const double L = 160;
    for (int i = 0; i <= 40; ++i) {
      double s = i / 40.0, w = 0.6 * L * 0.12 * (1.4845 * std::sqrt(s) - 0.63 * s - 1.758 * s * s + 1.4215 * s * s * s - 0.5075 * s * s * s * s);
      body.emplace_back(cvRound(head_x + s * L), cvRound(y - w));
    }
    for (int i = 40; i >= 0; --i) {
      double s = i / 40.0, w = 0.6 * L * 0.12 * (1.4845 * std::sqrt(s) - 0.63 * s - 1.758 * s * s + 1.4215 * s * s * s - 0.5075 * s * s * s * s);
      body.emplace_back(cvRound(head_x + s * L), cvRound(y + w));
    }
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{body}, cv::Scalar(40), cv::LINE_AA);
  }
  cv::Mat noise(size, CV_8S);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4);
  cv::Mat out;
  img.convertTo(out, CV_16S);
  out += cv::Mat_<short>(noise);
  out.convertTo(img, CV_8U);
  return img;
}

koi::tracking::TrackOptions options() {
  koi::tracking::TrackOptions o;
  o.pixels_per_metre = 1000;
  o.fps = 50;
  return o;
}

std::string write_video(const TempDir& dir, int frames, double speed_px, double start_x = 100) {
  std::string path = dir / "fish.avi";
  cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, {400, 240}, false);
  EXPECT_TRUE(w.isOpened());
  for (int i = 0; i < frames; ++i) w.write(fish_frame({400, 240}, start_x - speed_px * i, 120, i));
  return path;
}

TEST(TrackingInputs, MissingAndCorruptFilesAreClearErrors) {
  TempDir dir("corrupt");
  EXPECT_THROW(koi::tracking::track(dir / "nope.avi", options()), TrackingError);
  std::ofstream(dir / "garbage.avi") << "this is not a video at all";
  try {
    koi::tracking::track(dir / "garbage.avi", options());
    FAIL() << "garbage accepted";
  } catch (const TrackingError& e) {
    EXPECT_NE(std::string(e.what()).find("garbage.avi"), std::string::npos) << e.what();
  }
}

TEST(TrackingInputs, EmptyFolderAndEmptyPatternAreClearErrors) {
  TempDir dir("empty");
  try {
    koi::tracking::track(dir.path.string(), options());
    FAIL();
  } catch (const TrackingError& e) {
    EXPECT_NE(std::string(e.what()).find("no images"), std::string::npos) << e.what();
  }
  EXPECT_THROW(koi::tracking::track(dir / "*.png", options()), TrackingError);
}

TEST(TrackingInputs, TruncatedVideoKeepsTheFramesItHasAndFlagsTheRest) {
  TempDir dir("trunc");
  std::string path = write_video(dir, 30, -2.0);
  auto size = fs::file_size(path);
  fs::resize_file(path, size * 6 / 10);
  koi::MidlineSet m = koi::tracking::track(path, options());
  ASSERT_GE(m.frames.size(), 10u);
  int good = 0, flagged = 0;
  for (const auto& f : m.frames) (f.ok() ? good : flagged)++;
  EXPECT_GT(good, 10);
  // The AVI header announces 30 frames; the missing ones are reported, not silently dropped
  // (up to the last one: containers' frame counts are often one too high, see frame_source.cpp).
  EXPECT_GE(m.frames.size(), 29u);
  EXPECT_GT(flagged, 0);
}

TEST(TrackingInputs, VideoWithoutFishGivesFlaggedFrames) {
  TempDir dir("nofish");
  std::string path = dir / "empty.avi";
  {
    cv::VideoWriter w(path, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, {400, 240}, false);
    for (int i = 0; i < 10; ++i) w.write(fish_frame({400, 240}, 0, 0, i, false));
  }
  koi::MidlineSet m = koi::tracking::track(path, options());
  ASSERT_EQ(m.frames.size(), 10u);
  for (const auto& f : m.frames) {
    EXPECT_FALSE(f.ok());
    EXPECT_NE(f.flag.find("no fish"), std::string::npos) << f.flag;
  }
}

TEST(TrackingInputs, FishLeavingTheImageIsFlaggedNotLost) {
  TempDir dir("leave");
  // Swims left at 12 px per frame from x = 180: its head leaves the 400 px image after frame 15.
  std::string path = write_video(dir, 30, 12.0, 180);
  koi::MidlineSet m = koi::tracking::track(path, options());
  ASSERT_EQ(m.frames.size(), 30u);
  EXPECT_TRUE(m.frames[2].ok()) << m.frames[2].flag;
  int edge = 0;
  for (const auto& f : m.frames) edge += f.flag.find("edge") != std::string::npos ? 1 : 0;
  EXPECT_GT(edge, 0);
  EXPECT_FALSE(m.frames.back().ok());
}

TEST(TrackingInputs, ImageSequenceWithAnUnreadableFile) {
  TempDir dir("seq");
  for (int i = 0; i < 8; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "f%d.png", i);
    cv::imwrite(dir / name, fish_frame({400, 240}, 100 + 3 * i, 120, i));
  }
  std::ofstream(dir / "f8.png") << "broken";
  koi::tracking::TrackOptions o = options();
  o.fps = 0;
  EXPECT_THROW(koi::tracking::track(dir.path.string(), o), TrackingError);  // no frame rate
  o.fps = 50;
  koi::MidlineSet m = koi::tracking::track(dir / "f*.png", o);
  ASSERT_EQ(m.frames.size(), 9u);
  EXPECT_EQ(m.fps_source, "flag");
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(m.frames[i].ok()) << m.frames[i].flag;
    // Blunt head on the left: the snout is the leftmost point.
    EXPECT_LT(m.frames[i].points_px.front().x(), m.frames[i].points_px.back().x());
    EXPECT_NEAR(m.frames[i].points_px.front().x(), 100 + 3 * i, 1.5);
  }
  EXPECT_FALSE(m.frames[8].ok());
  EXPECT_NEAR(m.frames[4].time_s, 4 / 50.0, 1e-12);
}

TEST(TrackingInputs, ContainerFrameRateUnlessTheFlagIsGiven) {
  TempDir dir("fps");
  std::string path = write_video(dir, 6, -1.0);
  koi::tracking::TrackOptions o = options();
  o.fps = 0;
  koi::MidlineSet m = koi::tracking::track(path, o);
  EXPECT_EQ(m.fps_source, "container");
  EXPECT_NEAR(m.fps, 25.0, 1e-9);
  EXPECT_THROW(koi::tracking::track(path, koi::tracking::TrackOptions{}), TrackingError);  // no scale
}

TEST(TrackingInputs, BodyLengthSetsTheScale) {
  TempDir dir("scale");
  std::string path = write_video(dir, 6, -1.0);
  koi::tracking::TrackOptions o = options();
  o.pixels_per_metre = 0;
  o.body_length_m = 0.16;
  koi::MidlineSet m = koi::tracking::track(path, o);
  // The drawn fish is 160 px long, so about 1000 px per metre.
  EXPECT_NEAR(m.pixels_per_metre, 1000.0, 20.0);
  // The scale then puts the drawing where it is in metres: the snout, drawn at (100 + i, 120) px
  // with the true 1000 px/m, is at (0.1 + 0.001 i, −0.12) m (rows point down, world y up). Within
  // 1 px of tracking (1 mm) plus the scale's 2 % bar above at 0.12 m from the origin (2.4 mm);
  // measured: 1.1 mm in x, 0.7 mm in y, with the scale 0.55 % high.
  for (int i = 0; i < 6; ++i) {
    ASSERT_TRUE(m.frames[i].ok()) << m.frames[i].flag;
    EXPECT_NEAR(m.frames[i].points_m.front().x(), 0.1 + 0.001 * i, 0.0034) << "frame " << i;
    EXPECT_NEAR(m.frames[i].points_m.front().y(), -0.12, 0.0034) << "frame " << i;
  }
}

}  // namespace
