// The renderer's truth must describe what it draws: the silhouette's skeleton lies on the truth
// midline, the points are equally spaced in arc length, and the video is readable.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <opencv2/ximgproc.hpp>

#include "koi/render.hpp"

using namespace koi;
namespace fs = std::filesystem;

static Case load(const char* name) { return read_case(std::string(KOI_SOURCE_DIR) + "/data/cases/" + name + ".json"); }

static double distance_to_polyline(const Vec2& p, const std::vector<Vec2>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < line.size(); ++i) {
    Vec2 a = line[i - 1], d = line[i] - a;
    double u = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + u * d - p).norm());
  }
  return best;
}

class Skeleton : public ::testing::TestWithParam<const char*> {};

// For every frame of a burst, at the renderer's default scale (4000 px/m, a 222 px body): each
// skeleton pixel of the drawn silhouette (away from the ends, where thinning makes spurs into
// the snout and the fin corners) is within one pixel of the truth midline, and the truth
// midline's interior points are within one pixel of the skeleton. (The medial axis of a tapering
// body is not exactly its midline where it is strongly bent: at 6000 px/m the MT tail shows a
// 1.09 px gap at s = 0.83 L, i.e. 0.05 % L; the sub-pixel test below checks the drawing exactly.)
TEST_P(Skeleton, SilhouetteSkeletonLiesOnTruthMidline) {
  Case c = load(GetParam());
  RenderOptions o;
  o.midline_points = 101;
  o.caudal_fin = false;       // the fin's own medial axis is not the body midline
  FrameRenderer r(c, default_trajectory(o, 0.0, 1.0), o);
  const int frames = static_cast<int>(c.kinematics.burst_envelope.burst_T * c.kinematics.T_s * o.fps);
  for (int k = 0; k < frames; k += 3) {
    MidlineFrame truth;
    r.render(k, truth);
    cv::Mat bin, skel;
    cv::threshold(r.last_mask(), bin, 127, 255, cv::THRESH_BINARY);
    cv::ximgproc::thinning(bin, skel, cv::ximgproc::THINNING_GUOHALL);
    std::vector<cv::Point> pix;
    cv::findNonZero(skel, pix);
    ASSERT_GT(pix.size(), 100u);
    const double L_px = c.length_m * o.pixels_per_metre;
    std::vector<Vec2> core(truth.points_px.begin() + 8, truth.points_px.end() - 8);  // 0.08 .. 0.92 L
    double worst = 0;
    for (const auto& p : pix) {
      Vec2 q(p.x, p.y);  // pixel centres sit at integer coordinates (OpenCV drawing convention)
      if ((q - truth.points_px.front()).norm() < 0.1 * L_px || (q - truth.points_px.back()).norm() < 0.1 * L_px) continue;
      worst = std::max(worst, distance_to_polyline(q, truth.points_px));
    }
    EXPECT_LE(worst, 1.0) << GetParam() << " frame " << k;
    std::vector<Vec2> skel_pts;
    for (const auto& p : pix) skel_pts.emplace_back(p.x, p.y);
    for (const auto& t : core) {
      double best = 1e9;
      for (const auto& q : skel_pts) best = std::min(best, (q - t).norm());
      EXPECT_LE(best, 1.0) << GetParam() << " frame " << k;
    }
  }
}

// Exact check of the drawing: along the truth normal at each interior point the silhouette's two
// edges (where the anti-aliased mask crosses one half) sit at ±w from the truth point.
TEST_P(Skeleton, EdgesAlongTruthNormalsAreAtTheHalfWidth) {
  Case c = load(GetParam());
  RenderOptions o;
  o.pixels_per_metre = 6000;
  o.width_px = 800;
  o.height_px = 400;
  o.midline_points = 41;
  o.caudal_fin = false;
  FrameRenderer r(c, default_trajectory(o, 0.0, 1.0), o);
  auto sample = [](const cv::Mat& m, const Vec2& p) {  // bilinear, pixel centres at integers
    int x = static_cast<int>(std::floor(p.x())), y = static_cast<int>(std::floor(p.y()));
    double fx = p.x() - x, fy = p.y() - y;
    auto at = [&](int yy, int xx) { return double(m.at<unsigned char>(yy, xx)); };
    return (1 - fy) * ((1 - fx) * at(y, x) + fx * at(y, x + 1)) + fy * ((1 - fx) * at(y + 1, x) + fx * at(y + 1, x + 1));
  };
  const int frames = static_cast<int>(c.kinematics.burst_envelope.burst_T * c.kinematics.T_s * o.fps);
  for (int k = 0; k < frames; k += 2) {
    MidlineFrame truth;
    r.render(k, truth);
    const cv::Mat& m = r.last_mask();
    for (int i = 2; i <= 37; ++i) {  // s = 0.05 .. 0.925 L
      Vec2 t = (truth.points_px[i + 1] - truth.points_px[i - 1]).normalized();
      Vec2 n(-t.y(), t.x());
      double edge[2];
      for (int side = 0; side < 2; ++side) {
        Vec2 dir = side ? -n : n;
        double prev = sample(m, truth.points_px[i]), step = 0.02;
        double d = 0;
        for (; d < 40; d += step) {
          double v = sample(m, truth.points_px[i] + (d + step) * dir);
          if (v < 127.5) {
            d += step * (prev - 127.5) / (prev - v);
            break;
          }
          prev = v;
        }
        edge[side] = d;
      }
      double w = truth.half_width_px[i];
      EXPECT_NEAR(edge[0], w, 0.3) << GetParam() << " frame " << k << " point " << i;
      EXPECT_NEAR(edge[1], w, 0.3) << GetParam() << " frame " << k << " point " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Paper, Skeleton, ::testing::Values("mt", "ht"));

TEST(Render, VideoAndTruthAgreeInLengthAndCount) {
  Case c = load("ht");
  RenderOptions o;
  o.frames = 12;
  o.noise_sigma = 0.02;
  o.blur_px = 1.0;
  o.specks = 10;
  o.uneven_light = 0.3;
  o.dark_corners = 0.3;
  fs::path dir = fs::temp_directory_path() / ("koi_render_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string video = (dir / "ht.avi").string();
  RenderResult res = render_video(c, default_trajectory(o, 0.08, 0.12), o, video);
  ASSERT_EQ(res.truth.frames.size(), 12u);
  cv::VideoCapture cap(video);
  ASSERT_TRUE(cap.isOpened());
  int n = 0;
  cv::Mat f;
  while (cap.read(f)) {
    EXPECT_EQ(f.cols, 640);
    ++n;
  }
  EXPECT_EQ(n, 12);
  EXPECT_FALSE(fs::exists(dir / "ht.partial.avi"));
  for (const auto& fr : res.truth.frames) {
    ASSERT_EQ(fr.points_px.size(), 21u);
    double chord = 0;
    for (int i = 1; i < 21; ++i) {
      double seg = (fr.points_m[i] - fr.points_m[i - 1]).norm();
      EXPECT_NEAR(seg, c.length_m / 20, 0.01 * c.length_m / 20) << "equal arc-length spacing";
      chord += seg;
    }
    EXPECT_NEAR(chord, c.length_m, 2e-3 * c.length_m);
  }
  fs::remove_all(dir);
}

// The truth in metres against the drawing (rather than against the renderer's own pixel
// truth): at 4000 px/m the silhouette's area in pixels is the body's area in m² times 4000², the
// body's area being 2 L² ∫₀¹ w(s) ds for any bending (the outline is offset along the midline's
// normals; the curvature term of the area element is odd across the midline); and each interior
// truth point, placed in the image with rows pointing down (x_px = x_m ppm, y_px = −y_m ppm),
// lies well inside the drawn body. A wrong scale moves the area by its square; a row axis not
// flipped puts the points off the fish.
TEST(Render, TruthInMetresLiesOnTheDrawnBody) {
  for (const char* name : {"mt", "ht"}) {
    const Case c = load(name);
    RenderOptions o;
    o.caudal_fin = false;  // the fin widens the drawing beyond the body of the truth
    FrameRenderer r(c, default_trajectory(o, 0.08, 0.12), o);
    const int n = 4000;  // Simpson on w(s); its √s nose limits it to ≈ 1e-6 relative
    double integral = 0;
    for (int i = 0; i <= n; ++i)
      integral += (i == 0 || i == n ? 1 : i % 2 ? 4 : 2) * c.body.half_width_L(double(i) / n) / (3.0 * n);
    const double area_m2 = 2 * c.length_m * c.length_m * integral, ppm = o.pixels_per_metre;
    for (int k = 0; k < 12; k += 3) {
      MidlineFrame truth;
      r.render(k, truth);
      const cv::Mat& mask = r.last_mask();
      // The anti-aliased coverage sums to the polygon's area, which the 400-node outline's chords
      // make differ from the body's by ≈ 1e-4 (measured |gap| ≤ 1.2e-4 over these frames); the
      // bar of 5e-4 catches a scale wrong by 0.025 %.
      const double drawn_m2 = cv::sum(mask)[0] / 255.0 / (ppm * ppm);
      std::printf("%s frame %d: drawn area / body area − 1 = %.2e\n", name, k, drawn_m2 / area_m2 - 1);
      EXPECT_NEAR(drawn_m2, area_m2, 5e-4 * area_m2) << name << " frame " << k;
      const int points = static_cast<int>(truth.points_m.size());
      int checked = 0;
      for (int i = 1; i + 1 < points; ++i) {
        // The nearest pixel is within 0.71 px of the point and reaches 0.71 px further: it is
        // wholly inside where the half-width exceeds 2 px (s ≤ 0.9 L on these bodies).
        if (c.body.half_width_L(double(i) / (points - 1)) * c.length_m * ppm < 2.0) continue;
        const cv::Point px(cvRound(truth.points_m[i].x() * ppm), cvRound(-truth.points_m[i].y() * ppm));
        ASSERT_TRUE(px.inside(cv::Rect(0, 0, mask.cols, mask.rows))) << name << " frame " << k << " point " << i;
        EXPECT_EQ(mask.at<unsigned char>(px), 255) << name << " frame " << k << " point " << i;
        ++checked;
      }
      EXPECT_GE(checked, 15) << name;
    }
  }
}

TEST(Render, TrajectoryCsvErrorsNameTheFile) {
  fs::path p = fs::temp_directory_path() / ("koi_traj_" + std::to_string(::getpid()) + ".csv");
  std::ofstream(p) << "t_s,x_m,y_m\n0,0,0\n";
  try {
    Trajectory::read_csv(p.string());
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string() + ": trajectory CSV needs a column heading_deg"), std::string::npos) << e.what();
  }
  std::ofstream(p) << "t_s,x_m,y_m,heading_deg\n0,0,0,0\n1,0.1,0,90\n";
  Pose mid = Trajectory::read_csv(p.string()).at(0.5);
  EXPECT_NEAR(mid.cm.x(), 0.05, 1e-12);
  EXPECT_NEAR(mid.heading_rad, std::numbers::pi / 4, 1e-12);
  fs::remove(p);
}

TEST(Render, SteadyArcKeepsSpeedAndTurns) {
  Trajectory t = Trajectory::steady({0, 0}, 0.0, 0.1, 1.0);
  Pose a = t.at(1.0), b = t.at(1.001);
  EXPECT_NEAR((b.cm - a.cm).norm() / 0.001, 0.1, 1e-6);
  EXPECT_NEAR(a.heading_rad, 1.0, 1e-12);
  EXPECT_NEAR(std::atan2(b.cm.y() - a.cm.y(), b.cm.x() - a.cm.x()), 1.0005, 1e-6);
}
