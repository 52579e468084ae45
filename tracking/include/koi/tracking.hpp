// koi::tracking — fish midlines from video (issue 3). A backlit or static-camera video (or an
// image sequence) goes in; a koi::MidlineSet comes out: per frame N points equally spaced in arc
// length from snout to tail tip, with half-widths, a quality score and a flag for frames that
// could not be tracked. Head and tail are decided over the whole clip (shape + temporal DP).
//
// Coordinates follow koi/formats.hpp: points_px with the top-left pixel's centre at (0, 0)
// (y down, OpenCV's convention: pixel (i, j) has its centre at (i, j)), points_m =
// (x_px / ppm, -y_px / ppm) plus the camera offset.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "koi/formats.hpp"

namespace koi::tracking {

// Bad input (unreadable video, empty folder, bad option); the message names the file.
struct TrackingError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class Polarity { automatic, dark_on_light, light_on_dark };
// flat: uniform or backlit background, estimated in every frame (works with a moving camera);
// median: static camera, background = per-pixel median of sampled frames;
// static_camera: static camera with a fish that may rest, light that may change and stimuli
//   that may move: a high percentile of sampled frames (a resting dark fish leaves a pixel
//   dark in fewer samples than the fraction kept), scaled by each frame's overall brightness,
//   and per pixel the weaker of its contrast and the flat background's (docs/tracking.md);
// automatic: flat or static_camera, whichever tracks more of the sampled frames.
// The numbering is part of `koi run`'s stage fingerprint: append, never renumber.
enum class Background { flat = 0, median = 1, automatic = 2, static_camera = 3 };
// "flat", "median", "static", "auto"; parse throws TrackingError on anything else.
Background parse_background(const std::string& name);
std::string background_name(Background b);

struct TrackOptions {
  int points = 21;
  Polarity polarity = Polarity::automatic;
  Background background = Background::automatic;
  // Segmentation threshold as a contrast fraction of the local background (0: automatic, Otsu).
  double threshold_contrast = 0.0;
  // The outline is where the contrast falls to this fraction of the fish's own contrast.
  double edge_fraction = 0.5;
  std::string roi_mask_path;        // optional image: non-zero pixels are where the fish may be
  // Optional round arena (dish, well) in pixels: the search is restricted to it, and a fish
  // touching its edge is flagged like one touching the image edge. radius 0: none.
  double arena_x_px = 0, arena_y_px = 0, arena_radius_px = 0;
  double fps = 0.0;                 // > 0: overrides the container's frame rate
  double pixels_per_metre = 0.0;    // scale, or
  double body_length_m = 0.0;       // scale from the median tracked length
  std::string camera_offsets_path;  // optional CSV frame,x_m,y_m: world position of pixel (0,0)
  int median_samples = 25;          // frames sampled for the median/static/auto background
  bool threaded = true;             // decode on a second thread
  // A head-fixed preparation (the head pinned, only the tail moves): the head is the end that
  // stays put, and meta "head_fixed" tells later stages there is no free-swimming trajectory.
  bool head_fixed = false;
};

// The error of a frame the container announced but the file does not hold (a truncated video):
// the sources report such frames flagged, and track() counts them into meta "truncated".
inline constexpr const char* kMissingFrameError = "not decodable (video truncated or corrupt)";

// One frame as read: an 8-bit grey image, or empty with a reason when it could not be read.
struct Frame {
  cv::Mat gray;
  // CV_8U, same size: 255 where the frame is strongly coloured, i.e. where a recording
  // program drew marks or stimuli over a grey picture of the fish; empty when nothing is.
  cv::Mat marks;
  std::string error;
};

// The file names an image sequence is made of (png, tif, jpg, bmp, pgm, ppm; any case).
bool is_image_name(const std::string& path);

// A video file (anything OpenCV's FFmpeg backend reads) or an image sequence (a folder, or a
// glob pattern such as "shots/*.png").
class FrameSource {
 public:
  static std::unique_ptr<FrameSource> open(const std::string& input);
  virtual ~FrameSource() = default;
  // false at the end of the input; a frame that cannot be decoded comes back with error set.
  virtual bool read(Frame& frame) = 0;
  virtual double container_fps() const = 0;  // 0 when the input has none
  virtual int frame_count() const = 0;       // announced count, -1 when unknown
  virtual cv::Size size() const = 0;
  virtual bool is_video() const = 0;
  const std::string& name() const { return name_; }

 protected:
  std::string name_;
};

// One frame's midline before head and tail are decided: end A to end B.
struct Observation {
  std::vector<cv::Point2d> points;   // N points, equal arc length, end A first
  std::vector<double> half_width_px;
  double length_px = 0.0;
  double quality = 0.0;              // 0..1
  double head_score = 0.0;           // > 0: end A looks like the head (blunter, darker)
  double blob_area_px = 0.0;         // segmented area, full-resolution pixels
  // The thin end's ridge beyond the segmented body (a larva's faint fin-fold tail), followed
  // until it fades: the length along which it was seen, and the length crossed under marks.
  double tail_seen_px = 0.0;
  double tail_hidden_px = 0.0;
  int other_fish = 0;  // other fish-like objects in the frame (FrameTracker::count_other_fish)
  std::string flag;                  // empty: tracked
  bool ok() const { return flag.empty(); }
};

// What the tracker learns from the first frames of a clip: polarity, scale of the search,
// thresholds, background model.
struct ClipModel {
  bool dark_fish = true;
  int coarse_factor = 4;          // segmentation runs on the image shrunk by this factor
  double threshold_contrast = 0;  // segmentation threshold (contrast fraction)
  double fish_width_px = 0;       // rough full width, sets the background filter size
  cv::Mat median_background;      // CV_32F full size (Background::median), else empty
  cv::Mat roi_mask;               // CV_8U full size (--roi and --arena together), or empty
  bool round_arena = false;       // roi_mask is (or includes) an arena's disc
  Background background = Background::flat;  // as used (automatic resolved)
  cv::Mat static_background;      // CV_32F full size (Background::static_camera), else empty
  double expected_area_px = 0;    // fish area on the sampled frames (0: unknown)
  double expected_length_px = 0;  // fish length on the sampled frames (0: unknown)
  std::string background_choice;  // how `automatic` decided (empty otherwise)
  double noise_contrast = 0;      // camera noise, one sigma, as a contrast (first frame)
  int sampled_frames = 0;          // frames the model was learnt from
  int frames_with_several_fish = 0;  // of those, tracked ones with another fish-like object
};

// Learns a ClipModel from sample frames (the first frame at least).
ClipModel learn_clip_model(const std::vector<cv::Mat>& samples, const TrackOptions& options);

// Tracks single frames; keeps the previous fish position to pick the same blob next frame.
class FrameTracker {
 public:
  FrameTracker(ClipModel model, TrackOptions options);
  ~FrameTracker();
  FrameTracker(FrameTracker&&) noexcept;
  // marks: Frame::marks (may be empty).
  Observation track(const cv::Mat& gray, const cv::Mat& marks = cv::Mat());
  // Also count, in each tracked frame, other objects that pass for the same kind of fish
  // (Observation::other_fish); costs a midline per such object, so only the clip model does.
  void count_other_fish(bool on);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Decides for each frame whether end A is the head (true) by a Viterbi pass over the clip:
// head shape, continuity of the end positions, and motion towards the head. Returns one value
// per observation (ignored for flagged frames). offsets_px: camera offset per frame in pixels
// (may be empty).
std::vector<bool> choose_heads(const std::vector<Observation>& obs,
                               const std::vector<cv::Point2d>& offsets_px = {});

using ProgressCallback = std::function<void(int frames_done, int frames_total)>;
using StopRequested = std::function<bool()>;

// The whole pipeline. Frames that cannot be tracked are kept with a flag. When stop() becomes
// true the frames done so far are returned (meta "interrupted": true).
MidlineSet track(const std::string& input, const TrackOptions& options,
                 const ProgressCallback& progress = {}, const StopRequested& stop = {});

// Writes the input video with midline, head marker and frame number drawn on (atomically).
void write_overlay(const std::string& input, const MidlineSet& midlines, const std::string& path,
                   const ProgressCallback& progress = {}, const StopRequested& stop = {});

}  // namespace koi::tracking
