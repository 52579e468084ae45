// What the tracker learns about a clip before tracking it: polarity, the fish's rough width
// (which sets the coarse factor and the background filter), the segmentation threshold and the
// background model, and for `--background auto` which background model to use.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "koi/tracking.hpp"
#include "segmentation.hpp"

namespace koi::tracking {
namespace {

using namespace detail;

// Best blob of a contrast image for learning: integrated contrast, border blobs (walls,
// corner shadows) discounted, specks ignored.
const Blob* best_learning_blob(std::vector<Blob>& blobs, double border_weight = 0.2) {
  const Blob* best = nullptr;
  for (Blob& b : blobs) {
    b.score = b.area >= 6 ? b.sum_contrast * (b.touches_border ? border_weight : 1.0) : 0.0;
    if (b.score > 0 && (!best || b.score > best->score)) best = &b;
  }
  return best;
}

// The strongest compact blob away from the frame's border that each polarity's flat
// background leaves (integrated contrast).
double polarity_evidence(const cv::Mat& small, bool dark) {
  cv::Mat bg, contrast, labels;
  flat_background(small, dark, std::min(small.cols, small.rows) / 12.0, bg);
  contrast_image(small, bg, dark, contrast);
  auto blobs = find_blobs(contrast, std::clamp(otsu_contrast(contrast), 0.08, 0.6), cv::Mat(), labels);
  const Blob* best = best_learning_blob(blobs, 0.0);
  return best ? best->sum_contrast : 0.0;
}

// The brightest sample of each pixel (darkest for a light fish) after each sample is divided
// by its own local brightness over `window_px` (a few fish lengths): a larva that rests in one
// place while the arena is bright and is later covered by a dark stimulus (a looming disk)
// would otherwise stay in the static image, since its own sample is then the brightest one.
// The tracker scales the image by each frame's local brightness again (static_background), so
// only the relative pattern (walls, rims, specks) matters here.
void brightness_normalised_extreme(const std::vector<cv::Mat>& samples, bool dark, double window_px, cv::Mat& out) {
  const cv::Size full = samples[0].size();
  const int k = std::max(1, std::min(full.width, full.height) / 128);
  const double overall = cv::mean(samples[0])[0];
  const int window = 2 * std::max(1, static_cast<int>(std::lround(0.5 * window_px / k))) + 1;
  cv::Mat small, mean_small, mean_full, f, ratio;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    shrink(samples[i], k, small);
    small.convertTo(mean_small, CV_32F);
    local_mean(mean_small, window, mean_small);
    cv::resize(cv::max(mean_small, 1.0f), mean_full, full, 0, 0, cv::INTER_LINEAR);
    samples[i].convertTo(f, CV_32F);
    cv::divide(f, mean_full, ratio, overall);
    if (i == 0) ratio.copyTo(out);
    else if (dark) cv::max(out, ratio, out);
    else cv::min(out, ratio, out);
  }
}

// Camera noise as a contrast: the median absolute difference of horizontal neighbours (edges
// and the fish are a small part of the pixels) is 0.6745 sqrt(2) sigma for Gaussian noise.
double noise_contrast(const cv::Mat& first, bool dark) {
  std::vector<int> hist(256, 0);
  long n = 0;
  for (int y = 0; y < first.rows; y += 2) {
    const uchar* r = first.ptr<uchar>(y);
    for (int x = 1; x < first.cols; ++x) ++hist[std::abs(r[x] - r[x - 1])], ++n;
  }
  long acc = 0;
  int med = 0;
  while (med < 255 && (acc += hist[med]) < (n + 1) / 2) ++med;
  // Integer differences: a median of 0 or 1 means sigma below a grey level or so.
  const double sigma = std::max(0.5, static_cast<double>(med)) / (0.6745 * std::sqrt(2.0));
  const double level = cv::mean(first)[0];
  return sigma / std::max(dark ? level : 255.0 - level, 1.0);
}

// normalise_px > 0: the static image from brightness-normalised samples over that window.
ClipModel learn_one(const std::vector<cv::Mat>& samples, const TrackOptions& opt, Background mode,
                    double normalise_px = 0) {
  ClipModel m;
  m.background = mode;
  const cv::Mat& first = samples[0];
  // A static background leaves little but the fish, which may be a larva a few pixels wide:
  // learn it at twice the resolution.
  const bool fixed = mode == Background::static_camera;
  int k0 = std::max(1, std::min(first.cols, first.rows) / (fixed ? 256 : 128));
  cv::Mat small;
  shrink(first, k0, small);
  if (opt.polarity == Polarity::automatic) {
    // The fish is the minority class of a two-class split of the first frame.
    cv::Mat bin;
    cv::threshold(small, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
    m.dark_fish = cv::countNonZero(bin) * 2 > static_cast<int>(bin.total());
    // Wide dark stripes (a projected grating) make the dark class the majority even with a
    // dark fish: the dark object the flat background isolates overrules the split when it is
    // twice as strong as the light one. Not the other way: a bright prey dot or glare on a
    // light dish would then pass for a light fish.
    if (!m.dark_fish && polarity_evidence(small, true) > 2.0 * polarity_evidence(small, false)) m.dark_fish = true;
  } else {
    m.dark_fish = opt.polarity == Polarity::dark_on_light;
  }
  if (mode == Background::median) {
    if (samples.size() < 3) throw TrackingError("median background needs at least 3 frames");
    percentile_image(samples, 0.5, m.median_background);
  } else if (mode == Background::static_camera) {
    if (samples.size() < 3) throw TrackingError("static background needs at least 3 frames");
    // A larva may rest in one place for most of a clip and dart off at the end: the brightest
    // sample (darkest for a light fish) sees the background wherever the fish left once. A
    // bright transient (a prey dot) can only raise the static image, and the flat background
    // it is combined with keeps that from becoming a dark blob.
    if (normalise_px > 0) brightness_normalised_extreme(samples, m.dark_fish, normalise_px, m.static_background);
    else percentile_image(samples, m.dark_fish ? 1.0 : 0.0, m.static_background);
  }
  // Rough fish width first (sets the coarse factor and the background filter size).
  m.fish_width_px = std::min(first.cols, first.rows) / 12.0;
  cv::Mat roi_small;
  if (!opt.roi_mask_path.empty()) {
    m.roi_mask = cv::imread(opt.roi_mask_path, cv::IMREAD_GRAYSCALE);
    if (m.roi_mask.empty()) throw TrackingError(opt.roi_mask_path + ": cannot read the region-of-interest mask image");
    if (m.roi_mask.size() != first.size())
      throw TrackingError(opt.roi_mask_path + ": mask is " + std::to_string(m.roi_mask.cols) + "x" +
                          std::to_string(m.roi_mask.rows) + " but the video is " + std::to_string(first.cols) +
                          "x" + std::to_string(first.rows));
  }
  if (opt.arena_radius_px > 0) {
    cv::Mat disc(first.size(), CV_8U, cv::Scalar(0));
    cv::circle(disc, {cvRound(opt.arena_x_px), cvRound(opt.arena_y_px)}, cvRound(opt.arena_radius_px), cv::Scalar(255),
               cv::FILLED);
    if (cv::countNonZero(disc) == 0) throw TrackingError("--arena: the circle lies outside the video's frame");
    if (m.roi_mask.empty()) m.roi_mask = disc;
    else cv::bitwise_and(m.roi_mask, disc, m.roi_mask);
    m.round_arena = true;
  }
  if (!m.roi_mask.empty()) {
    cv::Mat r;
    shrink(m.roi_mask, k0, r);
    roi_small = r > 127;
  }
  // Flat: the first frame with a blob. Static: the median over the sampled frames, since a
  // stimulus or a light change may win one frame but the fish is what recurs.
  std::vector<double> widths, areas;
  for (const cv::Mat& s : samples) {
    cv::Mat sm, bg, contrast, labels;
    shrink(s, k0, sm);
    // What remains of a static scene after subtraction is mostly at the frame's border, where
    // light changes differ from the arena's (outside a dish); it is not the fish.
    model_background(m, sm, k0, std::min(sm.cols, sm.rows) / (fixed ? 48.0 : 6.0), bg);
    contrast_image(sm, bg, m.dark_fish, contrast);
    double thr = opt.threshold_contrast > 0 ? opt.threshold_contrast : std::clamp(otsu_contrast(contrast), 0.08, 0.6);
    auto blobs = find_blobs(contrast, thr, roi_small, labels);
    if (const Blob* best = best_learning_blob(blobs, fixed ? 0.0 : 0.2)) {
      widths.push_back(std::max(2.0, blob_width(blob_mask(labels, *best)) * k0));
      areas.push_back(static_cast<double>(best->area) * k0 * k0);
      if (!fixed) break;
    }
  }
  if (!widths.empty()) {
    std::nth_element(widths.begin(), widths.begin() + widths.size() / 2, widths.end());
    m.fish_width_px = widths[widths.size() / 2];
    // The fish's size lets the tracker prefer it over larger leftovers of light changes.
    std::nth_element(areas.begin(), areas.begin() + areas.size() / 2, areas.end());
    if (fixed) m.expected_area_px = areas[areas.size() / 2];
  }
  m.noise_contrast = noise_contrast(first, m.dark_fish);
  m.coarse_factor = std::clamp(static_cast<int>(std::lround(m.fish_width_px / 5.0)), 1,
                               std::max(1, std::min(first.cols, first.rows) / 96));
  // Segmentation threshold on the background the tracker will actually use.
  if (opt.threshold_contrast > 0) {
    m.threshold_contrast = opt.threshold_contrast;
    return m;
  }
  int k = m.coarse_factor;
  cv::Mat sm, bg, contrast;
  shrink(first, k, sm);
  model_background(m, sm, k, m.fish_width_px / k, bg);
  contrast_image(sm, bg, m.dark_fish, contrast);
  double otsu = std::clamp(otsu_contrast(contrast), 0.08, 0.6);
  m.threshold_contrast = otsu;
  // Otsu alone drifts low when the fish covers a small part of the image (it splits the
  // background's own light variations); half the fish's own contrast is the natural level.
  cv::Mat labels;
  auto blobs = find_blobs(contrast, otsu, roi_small.size() == contrast.size() ? roi_small : cv::Mat(), labels);
  if (const Blob* best = best_learning_blob(blobs, fixed ? 0.0 : 0.2)) {
    std::vector<float> v;
    cv::Mat mask = blob_mask(labels, *best);
    cv::Mat c = contrast(best->box);
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x)
        if (mask.at<uchar>(y, x)) v.push_back(c.at<float>(y, x));
    std::nth_element(v.begin(), v.begin() + v.size() * 3 / 4, v.end());
    m.threshold_contrast = std::clamp(0.5 * v[v.size() * 3 / 4], otsu, 0.6);
  }
  return m;
}

// How a model does on the sampled frames: frames tracked, their length spread, the fish area.
struct Trial {
  std::vector<Observation> obs;  // per sampled frame
  int tracked = 0;
  int static_structures = 0;  // tracked "fish" that are also in the static image
  int several_fish = 0;       // tracked frames with another fish-like object
  double length_cv = 0;
  double median_area_px = 0, median_length_px = 0;
};

// How much of a tracked body's contrast is not in the static image, 0..1: a fish that moved
// at least once differs from the static image along its body, a wall or rim does not.
double change_along(const Observation& o, const cv::Mat& frame, const cv::Mat& static_image, bool dark) {
  // Light changes (a darkening arena) are divided out over the neighbourhood of the body.
  std::vector<cv::Point> pts;
  for (const cv::Point2d& p : o.points) pts.emplace_back(cvRound(p.x), cvRound(p.y));
  int pad = static_cast<int>(0.5 * o.length_px) + 1;
  cv::Rect box = cv::boundingRect(pts);
  box = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) & cv::Rect({}, frame.size());
  if (box.empty()) return 0.0;
  double gain = cv::mean(frame(box))[0] / std::max(cv::mean(static_image(box))[0], 1.0);
  // The body's own contrast against the surrounding background (its brightest part for a
  // dark fish, darkest for a light one).
  cv::Mat hist;
  int channels[] = {0}, bins[] = {256};
  float range[] = {0, 256};
  const float* ranges[] = {range};
  cv::Mat roi = frame(box);
  cv::calcHist(&roi, 1, channels, cv::Mat(), hist, 1, bins, ranges);
  double wanted = (dark ? 0.95 : 0.05) * box.area(), acc = 0, level = 0;
  for (int v = 0; v < 256; ++v) {
    acc += hist.at<float>(v);
    if (acc >= wanted) { level = v; break; }
  }
  double change = 0, own = 0;
  for (const cv::Point& p : pts) {
    int x = std::clamp(p.x, 0, frame.cols - 1), y = std::clamp(p.y, 0, frame.rows - 1);
    double b = gain * static_image.at<float>(y, x), i = frame.at<uchar>(y, x);
    change += dark ? (b - i) / std::max(b, 1.0) : (i - b) / std::max(255.0 - b, 1.0);
    own += dark ? (level - i) / std::max(level, 1.0) : (i - level) / std::max(255.0 - level, 1.0);
  }
  return own > 0 ? change / own : 0.0;
}

Trial trial(const ClipModel& m, const std::vector<cv::Mat>& samples, const TrackOptions& opt) {
  FrameTracker tracker(m, opt);
  tracker.count_other_fish(true);
  std::vector<double> lengths, areas;
  Trial t;
  for (const cv::Mat& s : samples) {
    t.obs.push_back(tracker.track(s));
    const Observation& o = t.obs.back();
    if (!o.ok()) continue;
    if (o.other_fish > 0) ++t.several_fish;
    lengths.push_back(o.length_px);
    areas.push_back(o.blob_area_px);
  }
  t.tracked = static_cast<int>(lengths.size());
  if (lengths.empty()) return t;
  double mean = 0, var = 0;
  for (double l : lengths) mean += l / lengths.size();
  for (double l : lengths) var += (l - mean) * (l - mean) / lengths.size();
  t.length_cv = std::sqrt(var) / mean;
  std::nth_element(areas.begin(), areas.begin() + areas.size() / 2, areas.end());
  t.median_area_px = areas[areas.size() / 2];
  std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
  t.median_length_px = lengths[lengths.size() / 2];
  return t;
}

// The fish is what most sampled frames agree on: their median area and length become the
// model's expectation (a moving stimulus's outline or a wall is then rejected by its size),
// and the model is tried again with it.
Trial calibrate(ClipModel& m, const std::vector<cv::Mat>& samples, const TrackOptions& opt) {
  Trial first = trial(m, samples, opt);
  if (first.tracked < 3) return first;
  m.expected_area_px = first.median_area_px;
  m.expected_length_px = first.median_length_px;
  return trial(m, samples, opt);
}

cv::Point2d centre(const Observation& o) {
  cv::Point2d c(0, 0);
  for (const auto& p : o.points) c += p;
  return c / std::max<double>(o.points.size(), 1.0);
}

// Counts the frames where what flat tracks is a static structure (a wall): unchanged from the
// static image, and not where the static model finds the fish (a fish that rests or moves
// less than its length is in the static image too, but then what the static model finds lies
// on the same body).
int count_static_structures(const Trial& flat, const Trial& fixed, const std::vector<cv::Mat>& samples,
                            const ClipModel& fixed_model) {
  int n = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Observation& f = flat.obs[i];
    if (!f.ok()) continue;
    const Observation& s = fixed.obs[i];
    if (s.ok()) {
      double nearest = 1e300, wide = 0;
      for (std::size_t j = 0; j < f.points.size(); ++j) {
        nearest = std::min(nearest, cv::norm(f.points[j] - centre(s)));
        wide = std::max(wide, f.half_width_px[j]);
      }
      if (nearest < 2.0 * wide + 2.0) continue;
    }
    if (change_along(f, samples[i], fixed_model.static_background, fixed_model.dark_fish) < 0.4) ++n;
  }
  return n;
}

std::string describe(const char* name, const Trial& t, std::size_t n) {
  char buf[192];
  if (t.static_structures > 0)
    std::snprintf(buf, sizeof buf, "%s tracks %d of %zu sampled frames, %d of them a static structure (length CV %.1f %%)",
                  name, t.tracked, n, t.static_structures, 100.0 * t.length_cv);
  else
    std::snprintf(buf, sizeof buf, "%s tracks %d of %zu sampled frames (length CV %.1f %%)", name, t.tracked, n,
                  100.0 * t.length_cv);
  return buf;
}

bool better(const Trial& a, const Trial& b) {
  return a.tracked > b.tracked || (a.tracked == b.tracked && a.tracked > 0 && a.length_cv < b.length_cv);
}

// The static model in two variants, the brightest sample as it is and after dividing each
// sample by its local brightness over 2.5 fish lengths (the length the first variant finds);
// the one that tracks more sampled frames (then the steadier length) is kept. The second wins
// where a resting larva is later covered by a dark stimulus; the first where the frame is only
// a few fish lengths across (a head-fixed larva), where local brightness is the fish's own.
ClipModel learn_static(const std::vector<cv::Mat>& samples, const TrackOptions& opt, Trial& t, std::string& variant) {
  ClipModel plain = learn_one(samples, opt, Background::static_camera);
  t = calibrate(plain, samples, opt);
  variant = "plain";
  // Tracking every sampled frame leaves the second variant only a steadier length to win by,
  // not worth learning it again (0.3-0.7 s of CPU for 25 full frames at 1080p).
  if (!(plain.expected_length_px > 0) || t.tracked == static_cast<int>(samples.size())) return plain;
  ClipModel norm = learn_one(samples, opt, Background::static_camera, 2.5 * plain.expected_length_px);
  Trial tn = calibrate(norm, samples, opt);
  if (!better(tn, t)) return plain;
  t = std::move(tn);
  variant = "brightness-normalised";
  return norm;
}

}  // namespace

Background parse_background(const std::string& name) {
  if (name == "flat") return Background::flat;
  if (name == "median") return Background::median;
  if (name == "static") return Background::static_camera;
  if (name == "auto") return Background::automatic;
  throw TrackingError("unknown background '" + name + "' (flat, median, static or auto)");
}

std::string background_name(Background b) {
  switch (b) {
    case Background::flat: return "flat";
    case Background::median: return "median";
    case Background::static_camera: return "static";
    case Background::automatic: return "auto";
  }
  return "?";
}

ClipModel learn_clip_model(const std::vector<cv::Mat>& samples, const TrackOptions& opt) {
  if (samples.empty() || samples[0].empty()) throw TrackingError("no frame to learn the background from");
  if (opt.background == Background::static_camera) {
    if (samples.size() < 3) throw TrackingError("static background needs at least 3 frames");
    Trial t;
    std::string variant;
    ClipModel m = learn_static(samples, opt, t, variant);
    m.background_choice = "static (" + variant + "): " + describe("static", t, samples.size());
    m.sampled_frames = static_cast<int>(samples.size()), m.frames_with_several_fish = t.several_fish;
    return m;
  }
  if (opt.background != Background::automatic) return learn_one(samples, opt, opt.background);
  if (samples.size() < 3) {
    ClipModel m = learn_one(samples, opt, Background::flat);
    m.background_choice = "flat: fewer than 3 frames to learn a static background from";
    return m;
  }
  // Each candidate tracks the sampled frames; the one that tracks more of them wins, and on a
  // tie the steadier length. A head-fixed fish is part of any static background, so there
  // flat wins; dish walls and rims touch or merge with the fish under flat, so there static does.
  ClipModel flat = learn_one(samples, opt, Background::flat);
  Trial ts;
  std::string variant;
  ClipModel fixed = learn_static(samples, opt, ts, variant);
  Trial tf = calibrate(flat, samples, opt);
  tf.static_structures = count_static_structures(tf, ts, samples, fixed);
  // What flat finds is not a fish where it is in the static image as well (a dish wall).
  const int flat_moving = tf.tracked - tf.static_structures;
  bool use_static = ts.tracked > flat_moving || (ts.tracked == flat_moving && ts.tracked > 0 && ts.length_cv < tf.length_cv);
  ClipModel m = use_static ? std::move(fixed) : std::move(flat);
  m.sampled_frames = static_cast<int>(samples.size());
  m.frames_with_several_fish = use_static ? ts.several_fish : tf.several_fish;
  m.background_choice = std::string(use_static ? "static" : "flat") + ": " +
                        describe(("static (" + variant + ")").c_str(), ts, samples.size()) + ", " +
                        describe("flat", tf, samples.size());
  return m;
}

}  // namespace koi::tracking
