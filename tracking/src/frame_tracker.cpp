// Per-frame segmentation and blob choice. Everything that looks at whole images runs on a copy
// shrunk by the clip's coarse factor (the fish stays several pixels wide there), which is what
// makes 640x512 at hundreds of frames per second possible; only the midline refinement samples
// the full-resolution image, and only along the body.
#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "koi/tracking.hpp"
#include "midline.hpp"
#include "segmentation.hpp"

namespace koi::tracking {

using namespace detail;

namespace {

// Mean over s0..s1 (fractions of the length) of the darkest contrast across each section of
// the body. A larva's head holds two dark eyes beside a paler midline and its fin-fold tail is
// faint, so the section's maximum, not the midline's own value, is what tells the two apart.
double section_contrast(const std::vector<cv::Point2d>& p, const std::vector<double>& w, const ContrastSampler& f,
                        double s0, double s1) {
  const int n = static_cast<int>(p.size());
  double sum = 0;
  int cnt = 0;
  for (int i = 1; i + 1 < n; ++i) {
    double sv = static_cast<double>(i) / (n - 1);
    if (sv < s0 || sv > s1) continue;
    cv::Point2d t = p[i + 1] - p[i - 1];
    double tn = std::hypot(t.x, t.y);
    if (tn <= 0) continue;
    cv::Point2d nrm(-t.y / tn, t.x / tn);
    double best = 0;
    for (double u : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
      cv::Point2d q = p[i] + nrm * (u * w[i]);
      if (f.inside(q.x, q.y)) best = std::max(best, f(q.x, q.y));
    }
    sum += best, ++cnt;
  }
  return cnt ? sum / cnt : 0.0;
}

constexpr double kMaxFinFoldHalfWidthPx = 2.0;

struct RidgeExtension {
  double seen_px = 0, hidden_px = 0;
};

// A larva's fin-fold tail is 1-2 px wide and fainter than the segmentation threshold, so the
// segmented body ends where the trunk does; its ridge is followed on the background-subtracted
// image until it fades (below `level`), from the thinner end of the midline.
RidgeExtension extend_thin_end(MidlineResult& mr, const ContrastSampler& f, const cv::Mat& marks, double level,
                               int n_points) {
  RidgeExtension ext;
  const int n = static_cast<int>(mr.points.size());
  if (n < 5) return ext;
  // The same sections as the head score's width term: a larva's head is narrow between its
  // eyes at the very front, so the ends themselves do not tell.
  double wa = 0, wb = 0;
  for (int i = 0; i < n; ++i) {
    double sv = static_cast<double>(i) / (n - 1);
    if (sv >= 0.1 && sv <= 0.3) wa += mr.half_width_px[i];
    if (sv >= 0.7 && sv <= 0.9) wb += mr.half_width_px[i];
  }
  const bool at_b = wb <= wa;
  std::vector<cv::Point2d> pts = mr.points;
  std::vector<double> w = mr.half_width_px;
  if (!at_b) std::reverse(pts.begin(), pts.end()), std::reverse(w.begin(), w.end());
  // Only a fin fold a pixel or two wide fades into a ridge; the wider tail of an adult fish
  // (a caudal fin, its lobes) ends at its outline, found already.
  double end_w = 0;
  int cnt = 0;
  for (int i = 0; i < n; ++i) {
    double sv = static_cast<double>(i) / (n - 1);
    if (sv >= 0.85 && sv <= 0.95) end_w += w[i], ++cnt;
  }
  if (cnt == 0 || end_w / cnt > kMaxFinFoldHalfWidthPx) return ext;
  cv::Point2d dir = pts[n - 1] - pts[n - 3];
  RidgeResult r = follow_ridge(f, marks, pts[n - 1], dir, level, 0.6 * mr.length_px);
  ext.seen_px = r.seen_px, ext.hidden_px = r.hidden_px;
  if (r.points.empty()) return ext;
  pts.insert(pts.end(), r.points.begin(), r.points.end());
  w.insert(w.end(), r.half_width_px.begin(), r.half_width_px.end());
  if (!at_b) std::reverse(pts.begin(), pts.end()), std::reverse(w.begin(), w.end());
  mr.length_px = resample(pts, &w, n_points, mr.points, &mr.half_width_px);
  mr.half_width_px.front() = mr.half_width_px.back() = 0.0;
  return ext;
}

// Other blobs that pass for the same kind of fish as the one chosen (blobs[chosen]): about as
// large and as dark, away from the image border, with a segmented midline within 30 % of its
// segmented length (length_px, before the tail's ridge).
// Scores do not matter here (they favour the fish's previous place, which a second fish is not).
int other_fish_in(const std::vector<Blob>& blobs, std::size_t chosen, const cv::Mat& labels, int k,
                  const ContrastSampler& f, double length_px, const TrackOptions& opt) {
  const Blob& fish = blobs[chosen];
  int n = 0;
  for (std::size_t c = 0; c < blobs.size(); ++c) {
    const Blob& b = blobs[c];
    if (c == chosen || b.touches_border || b.area < 0.5 * fish.area || b.area > 2.0 * fish.area ||
        b.sum_contrast < 0.3 * fish.sum_contrast)
      continue;
    cv::Mat mask = blob_mask(labels, b);
    cv::Point origin(b.box.x * k, b.box.y * k);
    MidlineResult mr;
    std::string why;
    const double F = fish_contrast(mask, origin, k, f);
    if (F > 0 && extract_midline(mask, origin, k, f, opt.edge_fraction * F, opt.points, mr, why) &&
        std::abs(mr.length_px / length_px - 1.0) < 0.3)
      ++n;
  }
  return n;
}

}  // namespace

struct FrameTracker::State {
  ClipModel model;
  TrackOptions opt;
  cv::Mat roi_small;
  cv::Mat roi_rim_small;  // the region's outermost pixels: a blob on them touches its edge
  cv::Mat median_small, static_small, static_mean;
  StaticScratch static_tmp;
  bool have_prev = false;
  bool count_others = false;
  cv::Point2d prev_centroid;
  double prev_area = 0, prev_length_small = 0;
  // Scratch, reused between frames.
  cv::Mat small, bg, contrast, labels;
};

FrameTracker::FrameTracker(ClipModel model, TrackOptions options) : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.model = std::move(model);
  s.opt = std::move(options);
  {
    int k = s.model.coarse_factor;
    if (!s.model.median_background.empty()) shrink(s.model.median_background, k, s.median_small);
    if (!s.model.static_background.empty()) {
      shrink(s.model.static_background, k, s.static_small);
      local_mean(s.static_small, static_window(s.model.fish_width_px / k), s.static_mean);
    }
    if (!s.model.roi_mask.empty()) {
      cv::Mat r;
      shrink(s.model.roi_mask, k, r);
      s.roi_small = r > 127;
      cv::Mat inner;
      cv::erode(s.roi_small, inner, cv::Mat(), {-1, -1}, 1, cv::BORDER_CONSTANT, 0);
      s.roi_rim_small = s.roi_small & ~inner;
    }
  }
}

FrameTracker::~FrameTracker() = default;
FrameTracker::FrameTracker(FrameTracker&&) noexcept = default;
void FrameTracker::count_other_fish(bool on) { state_->count_others = on; }

Observation FrameTracker::track(const cv::Mat& gray, const cv::Mat& marks) {
  State& s = *state_;
  Observation obs;
  const int k = s.model.coarse_factor;
  cv::Size sz(gray.cols / k, gray.rows / k);
  shrink(gray, k, s.small);
  const double width_small = s.model.fish_width_px / k;
  if (!s.median_small.empty()) s.bg = s.median_small;
  else if (!s.static_small.empty())
    static_background(s.small, s.static_small, s.static_mean, s.model.dark_fish, width_small, s.bg, s.static_tmp);
  else flat_background(s.small, s.model.dark_fish, width_small, s.bg);
  contrast_image(s.small, s.bg, s.model.dark_fish, s.contrast);
  std::vector<Blob> blobs = find_blobs(s.contrast, s.model.threshold_contrast,
                                       s.roi_small.size() == sz ? s.roi_small : cv::Mat(), s.labels);
  // Specks are small, walls and corner shadows touch the border, the fish is near where it
  // was and about as large as on the sampled frames: score the integrated contrast with those.
  const int min_area = std::max(4, static_cast<int>(0.5 * width_small * width_small));
  const double expected_area = s.model.expected_area_px / (k * k);
  for (Blob& b : blobs) {
    b.score = b.area >= min_area ? b.sum_contrast * (b.touches_border ? 0.2 : 1.0) : 0.0;
    if (expected_area > 0 && b.score > 0) b.score *= std::exp(-std::abs(std::log(b.area / expected_area)));
    if (s.have_prev && b.score > 0) {
      double d = cv::norm(b.centroid - s.prev_centroid);
      b.score *= std::exp(-d / std::max(0.5 * s.prev_length_small, 2.0)) *
                 std::exp(-std::abs(std::log(b.area / std::max(s.prev_area, 1.0))));
    }
  }
  std::sort(blobs.begin(), blobs.end(), [](const Blob& a, const Blob& b) { return a.score > b.score; });

  detail::ContrastSampler sampler;
  sampler.gray = &gray;
  sampler.dark = s.model.dark_fish;
  if (!s.model.median_background.empty()) {
    sampler.background = &s.model.median_background;
    sampler.bg_factor = 1.0;
  } else {
    sampler.background = &s.bg;
    sampler.bg_factor = k;
  }

  std::string why = "no fish found";
  for (std::size_t c = 0; c < std::min<std::size_t>(blobs.size(), s.model.expected_length_px > 0 ? 5 : 3); ++c) {
    const Blob& b = blobs[c];
    // Far weaker than the best candidate (a corner shadow far from where the fish was): not the
    // fish, and taking it would switch objects silently.
    if (b.score <= 0 || b.score < 1e-3 * blobs[0].score) break;
    cv::Mat mask = blob_mask(s.labels, b);
    cv::Point origin(b.box.x * k, b.box.y * k);
    double F = detail::fish_contrast(mask, origin, k, sampler);
    if (F < s.model.threshold_contrast) {
      why = "no fish found (blob too faint)";
      continue;
    }
    detail::MidlineResult mr;
    if (!detail::extract_midline(mask, origin, k, sampler, s.opt.edge_fraction * F, s.opt.points, mr, why))
      continue;
    // Half the segmentation threshold, and at least four noise sigmas (a cross-section's best
    // of seven samples of noise stays below that). Lower, the real clips' follower runs on
    // along compression noise and drawn dots: their length CV grows (looming 12.4 -> 13.4 %).
    const double ridge_level = std::max(4.0 * s.model.noise_contrast, 0.5 * s.model.threshold_contrast);
    const double segmented_length_px = mr.length_px;  // before the tail's ridge, as other_fish_in measures
    const RidgeExtension tail = extend_thin_end(mr, sampler, marks, ridge_level, s.opt.points);
    if (s.model.expected_length_px > 0 && std::abs(std::log(mr.length_px / s.model.expected_length_px)) > std::log(1.6)) {
      why = "no fish found (no blob of the fish's length)";
      continue;
    }
    double max_w = *std::max_element(mr.half_width_px.begin(), mr.half_width_px.end());
    if (mr.length_px < 2.5 * 2.0 * max_w) {
      why = "no fish found (no elongated blob)";
      continue;
    }
    obs.points = std::move(mr.points);
    obs.half_width_px = std::move(mr.half_width_px);
    obs.length_px = mr.length_px;
    obs.quality = mr.valid_fraction;
    obs.blob_area_px = static_cast<double>(b.area) * k * k;
    obs.tail_seen_px = tail.seen_px;
    obs.tail_hidden_px = tail.hidden_px;
    // Blunt, dark head (eyes), thin and paler caudal peduncle or fin fold: compare the widths
    // and the darkness near the two ends.
    const int n = static_cast<int>(obs.half_width_px.size());
    auto mean_w = [&](double s0, double s1) {
      double sum = 0;
      int cnt = 0;
      for (int i = 0; i < n; ++i) {
        double sv = static_cast<double>(i) / (n - 1);
        if (sv >= s0 && sv <= s1) sum += obs.half_width_px[i], ++cnt;
      }
      return cnt ? sum / cnt : 0.0;
    };
    // Mirror-image ranges make the score antisymmetric: reversing the line negates it.
    obs.head_score = std::log(std::max(mean_w(0.1, 0.3), 0.05)) - std::log(std::max(mean_w(0.7, 0.9), 0.05));
    obs.head_score += std::log(std::max(section_contrast(obs.points, obs.half_width_px, sampler, 0.05, 0.3), 0.02)) -
                      std::log(std::max(section_contrast(obs.points, obs.half_width_px, sampler, 0.7, 0.95), 0.02));
    if (b.touches_border || mr.touches_edge) {
      obs.flag = "fish touches the image edge";
      obs.quality *= 0.5;
    } else if (s.roi_rim_small.size() == s.labels.size() && cv::countNonZero(mask & s.roi_rim_small(b.box)) > 0) {
      obs.flag = s.model.round_arena ? "fish touches the arena edge" : "fish touches the edge of the region of interest";
      obs.quality *= 0.5;
    }
    if (s.count_others) obs.other_fish = other_fish_in(blobs, c, s.labels, k, sampler, segmented_length_px, s.opt);
    s.have_prev = true;
    s.prev_centroid = b.centroid;
    s.prev_area = b.area;
    s.prev_length_small = obs.length_px / k;
    return obs;
  }
  obs.flag = why;
  obs.quality = 0.0;
  return obs;
}

}  // namespace koi::tracking
