// Tracking speed (issue 3: >= 500 fps at 640x512, issue 21: >= 300 fps at 1024x1024, on the
// 2-core machine). Renders MJPEG videos
// of the MT case with noise, blur, uneven light and specks, then reports frames per second for
//   decode      reading + decoding + grey conversion only (FrameSource),
//   process     per-frame tracking of frames already in memory (FrameTracker),
//   end to end  koi::tracking::track() on the file (decode thread + tracking thread),
// each the best of --repeats runs. Usage: koi_tracking_bench [--frames N] [--repeats R]
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <unistd.h>

#include <opencv2/core.hpp>

#include "koi/formats.hpp"
#include "koi/render.hpp"
#include "koi/tracking.hpp"

namespace fs = std::filesystem;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CPU time of the whole process (all threads): on a shared machine wall time mostly measures
// the neighbours, CPU time what the work itself costs.
double cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Figures {
  double decode_fps = 0, process_fps = 0, end_to_end_fps = 0, end_to_end_single_fps = 0;
  double decode_cpu_fps = 0, process_cpu_fps = 0;
  int frames = 0;
};

Figures measure(const std::string& video, double ppm, int repeats) {
  Figures best;
  koi::tracking::TrackOptions opt;
  opt.pixels_per_metre = ppm;
  opt.fps = 100;
  for (int r = 0; r < repeats; ++r) {
    // Decode only.
    auto src = koi::tracking::FrameSource::open(video);
    std::vector<cv::Mat> frames;
    koi::tracking::Frame f;
    double t0 = now_s(), c0 = cpu_s();
    while (src->read(f)) frames.push_back(f.gray.clone());
    double t_decode = now_s() - t0, c_decode = cpu_s() - c0;
    // Processing only (includes the clip model, learnt once per clip as in track()).
    t0 = now_s(), c0 = cpu_s();
    koi::tracking::ClipModel model = koi::tracking::learn_clip_model({frames[0]}, opt);
    koi::tracking::FrameTracker tracker(model, opt);
    int ok = 0;
    std::string why;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      koi::tracking::Observation o = tracker.track(frames[i]);
      if (o.ok()) ++ok;
      else if (why.empty()) why = "frame " + std::to_string(i) + ": " + o.flag;
    }
    double t_process = now_s() - t0, c_process = cpu_s() - c0;
    // End to end, threaded and not.
    t0 = now_s();
    koi::MidlineSet m = koi::tracking::track(video, opt);
    double t_e2e = now_s() - t0;
    opt.threaded = false;
    t0 = now_s();
    koi::tracking::track(video, opt);
    double t_single = now_s() - t0;
    opt.threaded = true;
    const double n = static_cast<double>(frames.size());
    best.frames = static_cast<int>(frames.size());
    best.decode_fps = std::max(best.decode_fps, n / t_decode);
    best.process_fps = std::max(best.process_fps, n / t_process);
    best.end_to_end_fps = std::max(best.end_to_end_fps, n / t_e2e);
    best.end_to_end_single_fps = std::max(best.end_to_end_single_fps, n / t_single);
    best.decode_cpu_fps = std::max(best.decode_cpu_fps, n / c_decode);
    best.process_cpu_fps = std::max(best.process_cpu_fps, n / c_process);
    if (ok != static_cast<int>(frames.size()))
      std::fprintf(stderr, "warning: %s: only %d of %zu frames tracked (first: %s)\n", video.c_str(), ok,
                   frames.size(), why.c_str());
  }
  return best;
}

void print_row(const char* name, const Figures& f) {
  std::printf("%-28s %7.0f (%6.0f)/s %7.0f (%6.0f)/s %10.0f/s %12.0f/s\n", name, f.decode_fps, f.decode_cpu_fps,
              f.process_fps, f.process_cpu_fps, f.end_to_end_fps, f.end_to_end_single_fps);
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 300, repeats = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
  }
  fs::path dir = fs::temp_directory_path() / ("koi_tracking_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  koi::Case c = koi::read_case(std::string(KOI_SOURCE_DIR) + "/data/cases/mt.json");
  std::printf("koi_tracking_bench: %d frames, best of %d, %u hardware threads, OpenCV threads %d\n", frames,
              repeats, std::thread::hardware_concurrency(), cv::getNumThreads());
  std::printf("wall-clock frames/s (and per CPU-second in brackets)\n");
  std::printf("%-28s %18s %18s %12s %14s\n", "video", "decode", "process", "end-to-end", "e2e 1 thread");
  struct Size { int w, h; };
  for (Size s : {Size{640, 512}, Size{1024, 1024}, Size{1920, 1080}}) {
    koi::RenderOptions o;
    o.width_px = s.w;
    o.height_px = s.h;
    o.pixels_per_metre = 4000.0 * s.w / 640.0;  // the fish spans the same part of the image
    o.frames = frames;
    o.noise_sigma = 0.02;
    o.blur_px = 1.0;
    o.uneven_light = 0.3;
    o.specks = 60;
    o.dark_corners = 0.5;
    std::string video = (dir / ("fish_" + std::to_string(s.w) + ".avi")).string();
    // Slow enough that the whole fish stays in view for the whole clip.
    koi::render_video(c, koi::default_trajectory(o, 0.06 / (frames / o.fps), frames / o.fps), o, video);
    Figures f = measure(video, o.pixels_per_metre, repeats);
    char name[64];
    std::snprintf(name, sizeof name, "%dx%d MJPEG (rendered)", s.w, s.h);
    print_row(name, f);
  }
  std::string trout = std::string(KOI_SHARED_DATA_DIR) + "/trout_silhouette.avi";
  if (fs::exists(trout)) {
    Figures f = measure(trout, 2000.0, std::max(repeats, 5));
    print_row("trout 640x512 MJPEG (real)", f);
  }
  fs::remove_all(dir);
  return 0;
}
