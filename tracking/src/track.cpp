// The tracking pipeline: decode (own thread) → per-frame midline → head/tail over the clip →
// scale and world coordinates → koi::MidlineSet.
#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "koi/tracking.hpp"

namespace fs = std::filesystem;

namespace koi::tracking {
namespace {

// Decoded frames handed from the decoding thread to the tracker; bounded so a fast decoder
// does not fill the memory.
class FrameQueue {
 public:
  explicit FrameQueue(std::size_t capacity) : capacity_(capacity) {}
  void push(Frame f) {
    std::unique_lock lock(mu_);
    not_full_.wait(lock, [&] { return q_.size() < capacity_ || closed_; });
    if (closed_) return;
    q_.push_back(std::move(f));
    not_empty_.notify_one();
  }
  bool pop(Frame& f) {
    std::unique_lock lock(mu_);
    not_empty_.wait(lock, [&] { return !q_.empty() || done_; });
    if (q_.empty()) return false;
    f = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return true;
  }
  void finish() {
    std::lock_guard lock(mu_);
    done_ = true;
    not_empty_.notify_all();
  }
  void close() {  // consumer gives up: unblock the producer
    std::lock_guard lock(mu_);
    closed_ = true;
    not_full_.notify_all();
  }
  bool closed() {
    std::lock_guard lock(mu_);
    return closed_;
  }

 private:
  std::size_t capacity_;
  std::deque<Frame> q_;
  std::mutex mu_;
  std::condition_variable not_empty_, not_full_;
  bool done_ = false, closed_ = false;
};

std::map<int, cv::Point2d> read_camera_offsets(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw TrackingError(path + ": cannot open the camera offset file");
  std::string line;
  if (!std::getline(in, line)) throw TrackingError(path + ": empty camera offset file");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.rfind("frame,x_m,y_m", 0) != 0) throw TrackingError(path + ": header must be frame,x_m,y_m");
  std::map<int, cv::Point2d> out;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty() || line == "\r") continue;
    std::istringstream ss(line);
    std::string a, b, c;
    std::getline(ss, a, ','), std::getline(ss, b, ','), std::getline(ss, c, ',');
    try {
      std::size_t ua = 0, ub = 0, uc = 0;
      int frame = std::stoi(a, &ua);
      double x = std::stod(b, &ub), y = std::stod(c, &uc);
      if (ua != a.size() || ub != b.size() || (uc != c.size() && c.substr(uc) != "\r")) throw std::invalid_argument(line);
      out[frame] = {x, y};
    } catch (const std::exception&) {
      throw TrackingError(path + ": line " + std::to_string(row) + ": expected frame,x_m,y_m numbers");
    }
  }
  return out;
}

// Frames sampled evenly over the clip for the median background (a separate decoding pass).
std::vector<cv::Mat> sample_frames(const std::string& input, int wanted) {
  auto src = FrameSource::open(input);
  int count = src->frame_count();
  int step = count > 0 ? std::max(1, count / std::max(wanted, 1)) : 1;
  std::vector<cv::Mat> out;
  Frame f;
  for (int i = 0; src->read(f); ++i) {
    if (f.gray.empty() || i % step != 0) continue;
    out.push_back(f.gray.clone());
    if (count <= 0 && static_cast<int>(out.size()) >= 2 * wanted) {  // unknown length: thin out
      std::vector<cv::Mat> half;
      for (std::size_t k = 0; k < out.size(); k += 2) half.push_back(out[k]);
      out.swap(half);
      step *= 2;
    }
  }
  return out;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// A head-fixed preparation: the head is the end that stays put. The Viterbi pass labels the
// ends consistently from frame to frame (even where it gets the whole clip backwards): of its
// two sets of ends, the one that spreads less about its per-coordinate median is the pinned
// head, and every frame then takes the end nearer that place, so no frame can flip.
void pin_heads(const std::vector<Observation>& obs, std::vector<bool>& a_is_head) {
  std::vector<cv::Point2d> ends[2];  // [0]: called heads, [1]: called tails
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (obs[i].points.empty()) continue;
    ends[0].push_back(a_is_head[i] ? obs[i].points.front() : obs[i].points.back());
    ends[1].push_back(a_is_head[i] ? obs[i].points.back() : obs[i].points.front());
  }
  if (ends[0].empty()) return;
  cv::Point2d place[2];
  double spread[2];
  for (int e = 0; e < 2; ++e) {
    std::vector<double> xs, ys, d;
    for (const auto& p : ends[e]) xs.push_back(p.x), ys.push_back(p.y);
    place[e] = {median_of(xs), median_of(ys)};
    for (const auto& p : ends[e]) d.push_back(cv::norm(p - place[e]));
    spread[e] = median_of(d);
  }
  const cv::Point2d pin = spread[0] <= spread[1] ? place[0] : place[1];
  for (std::size_t i = 0; i < obs.size(); ++i)
    if (!obs[i].points.empty())
      a_is_head[i] = cv::norm(obs[i].points.front() - pin) <= cv::norm(obs[i].points.back() - pin);
}

// Appends one MidlineFrame per observation: head first, scale and camera offsets applied,
// lengths far from the clip's median flagged. Returns the number of flagged frames.
int append_frames(std::vector<Observation>& obs, const std::vector<bool>& a_is_head,
                  const std::map<int, cv::Point2d>& camera, double median_length, MidlineSet& out) {
  const double ppm = out.pixels_per_metre;
  int flagged = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    Observation& o = obs[i];
    MidlineFrame mf;
    mf.frame = static_cast<int>(i);
    mf.time_s = static_cast<double>(i) / out.fps;
    if (!o.points.empty() && !a_is_head[i]) {
      std::reverse(o.points.begin(), o.points.end());
      std::reverse(o.half_width_px.begin(), o.half_width_px.end());
    }
    if (o.ok() && median_length > 0 && std::abs(o.length_px / median_length - 1.0) > 0.3)
      o.flag = "length far from the clip's median";
    cv::Point2d cam(0, 0);
    if (!camera.empty()) {
      auto it = camera.find(mf.frame);
      if (it == camera.end()) {
        if (o.flag.empty()) o.flag = "no camera offset for this frame";
      } else {
        cam = it->second;
      }
    }
    for (std::size_t p = 0; p < o.points.size(); ++p) {
      // Pixel centres are integers, both here (OpenCV) and in the format (docs/formats.md).
      double x = o.points[p].x, y = o.points[p].y;
      mf.points_px.emplace_back(x, y);
      mf.points_m.emplace_back(x / ppm + cam.x, -y / ppm + cam.y);
    }
    mf.half_width_px = o.half_width_px;
    mf.length_m = o.length_px / ppm;
    mf.quality = o.ok() ? std::clamp(o.quality, 0.0, 1.0) : std::min(o.quality, 0.5);
    mf.flag = o.flag;
    if (!mf.ok()) ++flagged;
    out.frames.push_back(std::move(mf));
  }
  return flagged;
}

// What koi track records about how it tracked the clip (koi.midlines/1 "meta").
nlohmann::json clip_meta(const TrackOptions& opt, const ClipModel& model, bool is_video, int flagged,
                         double median_length, bool interrupted) {
  nlohmann::json meta = {
      {"generator", "koi track"},
      {"input_kind", is_video ? "video" : "image sequence"},
      {"frames_flagged", flagged},
      {"polarity", model.dark_fish ? "dark fish on light background" : "light fish on dark background"},
      {"background", background_name(model.background)},
      {"threshold_contrast", model.threshold_contrast},
      {"edge_fraction", opt.edge_fraction},
      {"coarse_factor", model.coarse_factor},
      {"median_length_px", median_length},
      {"scale_source", opt.pixels_per_metre > 0 ? "pixels_per_metre" : "body_length"},
      {"interrupted", interrupted}};
  if (!model.background_choice.empty()) meta["background_choice"] = model.background_choice;
  if (model.sampled_frames > 0)
    meta["several_fish"] = {{"sampled_frames", model.sampled_frames},
                            {"with_another_fish_like_object", model.frames_with_several_fish}};
  if (opt.body_length_m > 0) meta["body_length_m"] = opt.body_length_m;
  if (!opt.camera_offsets_path.empty()) meta["camera_offsets"] = opt.camera_offsets_path;
  if (!opt.roi_mask_path.empty()) meta["roi_mask"] = opt.roi_mask_path;
  if (opt.arena_radius_px > 0)
    meta["arena_px"] = {{"x", opt.arena_x_px}, {"y", opt.arena_y_px}, {"radius", opt.arena_radius_px}};
  return meta;
}

// Every frame's observation, in order: frames are decoded on a second thread while this one
// tracks; the clip's background model is learnt first from frames spread over the clip.
struct ObservedClip {
  std::vector<Observation> obs;
  ClipModel model;
  bool interrupted = false;  // stop() asked for it: the frames so far
};

ObservedClip observe_frames(const std::string& input, FrameSource& src, const TrackOptions& opt,
                            const ProgressCallback& progress, const StopRequested& stop) {
  ObservedClip c;
  FrameQueue queue(16);
  std::exception_ptr decode_error;
  auto decode = [&] {
    try {
      Frame f;
      while (!queue.closed() && src.read(f)) queue.push(std::move(f));
    } catch (...) {
      decode_error = std::current_exception();
    }
    queue.finish();
  };
  std::thread decoder;
  if (opt.threaded) decoder = std::thread(decode);
  auto next = [&](Frame& f) {
    if (opt.threaded) return queue.pop(f);
    f.error.clear();
    return src.read(f);
  };
  struct Joiner {
    FrameQueue& q;
    std::thread& t;
    ~Joiner() {
      q.close();
      if (t.joinable()) t.join();
    }
  } joiner{queue, decoder};

  std::vector<Frame> pending;  // frames read before the clip model exists
  std::unique_ptr<FrameTracker> tracker;
  const int total = src.frame_count();
  auto track_one = [&](const Frame& f) {
    Observation o;
    if (f.gray.empty()) o.flag = f.error.empty() ? "empty frame" : f.error;
    else o = tracker->track(f.gray, f.marks);
    c.obs.push_back(std::move(o));
    if (progress) progress(static_cast<int>(c.obs.size()), total);
  };
  // Background models learnt from frames spread over the clip need those frames before the
  // first one is tracked: the frames are kept in memory up to kBufferBytes (one decoding
  // pass), beyond that they are sampled in a second pass over the input.
  constexpr std::size_t kBufferBytes = std::size_t{1} << 30;
  const bool sampled = opt.background != Background::flat;
  std::size_t pending_bytes = 0;
  auto start = [&](const std::vector<cv::Mat>& samples) {
    c.model = learn_clip_model(samples, opt);
    tracker = std::make_unique<FrameTracker>(c.model, opt);
    for (const Frame& p : pending) track_one(p);
    pending.clear();
  };
  auto pending_samples = [&] {
    std::vector<cv::Mat> samples;
    int step = std::max<int>(1, static_cast<int>(pending.size()) / std::max(opt.median_samples, 1));
    for (std::size_t i = 0; i < pending.size(); i += step)
      if (!pending[i].gray.empty()) samples.push_back(pending[i].gray);
    return samples;
  };
  Frame f;
  while (next(f)) {
    if (stop && stop()) {
      c.interrupted = true;
      break;
    }
    if (tracker) {
      track_one(f);
      continue;
    }
    pending_bytes += f.gray.total() + f.marks.total();
    pending.push_back(std::move(f));
    f = Frame{};
    if (!sampled && !pending.back().gray.empty()) start({pending.back().gray});
    else if (sampled && pending_bytes > kBufferBytes) start(sample_frames(input, opt.median_samples));
  }
  if (!tracker && sampled) {
    std::vector<cv::Mat> samples = pending_samples();
    if (!samples.empty()) start(samples);
  }
  if (decode_error) std::rethrow_exception(decode_error);
  if (!tracker) {
    if (pending.empty()) throw TrackingError(input + ": no frames could be read");
    throw TrackingError(input + ": none of the " + std::to_string(pending.size()) + " frames could be decoded");
  }

  return c;
}

}  // namespace

MidlineSet track(const std::string& input, const TrackOptions& opt, const ProgressCallback& progress,
                 const StopRequested& stop) {
  if (opt.points < 2) throw TrackingError("--points must be at least 2");
  if (!(opt.pixels_per_metre > 0) && !(opt.body_length_m > 0))
    throw TrackingError("give the scale: --pixels-per-metre or --body-length (metres)");
  if (!(opt.edge_fraction > 0 && opt.edge_fraction < 1)) throw TrackingError("edge fraction must be in (0, 1)");
  auto src = FrameSource::open(input);
  MidlineSet out;
  out.source = input;
  if (opt.fps > 0) {
    out.fps = opt.fps, out.fps_source = "flag";
  } else if (src->container_fps() > 0) {
    out.fps = src->container_fps(), out.fps_source = "container";
  } else {
    throw TrackingError(input + ": the input has no frame rate; give --fps");
  }
  std::map<int, cv::Point2d> camera;
  if (!opt.camera_offsets_path.empty()) camera = read_camera_offsets(opt.camera_offsets_path);

  ObservedClip clip = observe_frames(input, *src, opt, progress, stop);
  // One fish per video: a second one would be taken for the first whenever it scores better,
  // and the midlines would switch between them without a word.
  const ClipModel& model = clip.model;
  if (model.frames_with_several_fish >= std::max(3, (model.sampled_frames + 1) / 2))
    throw TrackingError(input + ": more than one fish (" + std::to_string(model.frames_with_several_fish) + " of " +
                        std::to_string(model.sampled_frames) +
                        " sampled frames hold another fish-like object); koi tracks one fish per video: give "
                        "--arena X,Y,R or --roi MASK around one of them");
  std::vector<Observation>& obs = clip.obs;
  const int total = src->frame_count();

  // Scale first: the head/tail pass wants camera offsets in pixels.
  std::vector<double> lengths;
  for (const auto& o : obs)
    if (o.ok()) lengths.push_back(o.length_px);
  const double median_length = median_of(lengths);
  out.pixels_per_metre = opt.pixels_per_metre;
  if (!(out.pixels_per_metre > 0)) {
    if (lengths.empty()) throw TrackingError(input + ": no frame was tracked, so --body-length cannot set the scale");
    out.pixels_per_metre = median_length / opt.body_length_m;
  }
  const double ppm = out.pixels_per_metre;
  std::vector<cv::Point2d> offsets_px(obs.size(), {0, 0});
  for (std::size_t i = 0; i < obs.size(); ++i) {
    auto it = camera.find(static_cast<int>(i));
    // World y is up, image y is down (see the header).
    if (it != camera.end()) offsets_px[i] = {it->second.x * ppm, -it->second.y * ppm};
  }
  std::vector<bool> a_is_head = choose_heads(obs, offsets_px);
  if (opt.head_fixed) pin_heads(obs, a_is_head);

  out.world_coordinates = !camera.empty();
  const int flagged = append_frames(obs, a_is_head, camera, median_length, out);
  out.meta = clip_meta(opt, clip.model, src->is_video(), flagged, median_length, clip.interrupted);
  // Read by the later stages: a pinned head has no free-swimming trajectory to fit or simulate.
  out.meta["head_fixed"] = opt.head_fixed;
  // The frames the container announced that the file ends before: all at the end of the clip.
  int missing = 0;
  for (auto it = out.frames.rbegin(); it != out.frames.rend() && it->flag == kMissingFrameError; ++it) ++missing;
  // Per frame (null where no midline was found): the faint tail's ridge beyond the segmented
  // body, seen and hidden under drawn marks (docs/tracking.md).
  nlohmann::json seen = nlohmann::json::array(), hidden = nlohmann::json::array();
  for (const Observation& o : obs) {
    seen.push_back(o.points.empty() ? nlohmann::json() : nlohmann::json(o.tail_seen_px));
    hidden.push_back(o.points.empty() ? nlohmann::json() : nlohmann::json(o.tail_hidden_px));
  }
  out.meta["tail_seen_px"] = std::move(seen);
  out.meta["tail_hidden_px"] = std::move(hidden);
  if (missing > 0) out.meta["truncated"] = {{"frames_announced", total}, {"frames_missing_at_end", missing}};
  return out;
}

}  // namespace koi::tracking
