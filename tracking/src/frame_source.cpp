// Frame input: videos through OpenCV's FFmpeg backend, image sequences through imgcodecs.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fnmatch.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "koi/tracking.hpp"
#include "libav_source.hpp"

namespace fs = std::filesystem;

namespace koi::tracking {
namespace {

// Marks drawn in colour (the same spread as libav_source.cpp's, from BGR here).

void colour_marks(const cv::Mat& bgr, cv::Mat& marks) {
  marks.release();
  if (bgr.channels() < 3 || bgr.depth() != CV_8U) return;
  cv::Mat ch[4], hi, lo;
  cv::split(bgr, ch);
  hi = cv::max(cv::max(ch[0], ch[1]), ch[2]);
  lo = cv::min(cv::min(ch[0], ch[1]), ch[2]);
  cv::Mat m = (hi - lo) > detail::kMarkSpread;
  if (cv::countNonZero(m) > 0) marks = m;
}

void to_gray(const cv::Mat& in, cv::Mat& out, cv::Mat& marks) {
  colour_marks(in, marks);
  if (in.channels() == 3) cv::cvtColor(in, out, cv::COLOR_BGR2GRAY);
  else if (in.channels() == 4) cv::cvtColor(in, out, cv::COLOR_BGRA2GRAY);
  else in.copyTo(out);
  if (out.depth() == CV_16U) out.convertTo(out, CV_8U, 1.0 / 257.0);
  else if (out.depth() != CV_8U) out.convertTo(out, CV_8U);
}

class VideoSource final : public FrameSource {
 public:
  explicit VideoSource(const std::string& path) {
    name_ = path;
    if (!fs::exists(path)) throw TrackingError(path + ": no such file");
    if (!cap_.open(path, cv::CAP_FFMPEG))
      throw TrackingError(path + ": cannot open as a video (not a video file, or corrupt)");
    fps_ = cap_.get(cv::CAP_PROP_FPS);
    if (!(fps_ > 0.0 && fps_ < 1e5)) fps_ = 0.0;
    count_ = static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_COUNT));
    if (count_ <= 0) count_ = -1;
    size_ = {static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_WIDTH)),
             static_cast<int>(cap_.get(cv::CAP_PROP_FRAME_HEIGHT))};
    if (size_.width <= 0 || size_.height <= 0) throw TrackingError(path + ": video has no frame size");
  }
  bool read(Frame& f) override {
    f.error.clear();
    if (!cap_.read(bgr_) || bgr_.empty()) {
      // FFmpeg skips undecodable packets itself; a read failure before the announced count means
      // the file ends early. Those frames are reported (flagged) rather than silently dropped,
      // except the last: many containers announce one frame more than they hold.
      if (count_ > 0 && read_ < count_ - 1) {
        ++read_;
        f.gray.release();
        f.marks.release();
        f.error = kMissingFrameError;
        return true;
      }
      return false;
    }
    ++read_;
    to_gray(bgr_, f.gray, f.marks);
    if (f.gray.size() != size_) size_ = f.gray.size();
    return true;
  }
  double container_fps() const override { return fps_; }
  int frame_count() const override { return count_; }
  cv::Size size() const override { return size_; }
  bool is_video() const override { return true; }

 private:
  cv::VideoCapture cap_;
  cv::Mat bgr_;
  double fps_ = 0;
  int count_ = -1, read_ = 0;
  cv::Size size_;
};


// Natural order ("f2" before "f10"): sequences are often numbered without zero padding.
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      na.erase(0, std::min(na.find_first_not_of('0'), na.size()));
      nb.erase(0, std::min(nb.find_first_not_of('0'), nb.size()));
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = i2, j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i, ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

class ImageSequence final : public FrameSource {
 public:
  ImageSequence(const std::string& input, std::vector<std::string> files) : files_(std::move(files)) {
    name_ = input;
    cv::Mat first = cv::imread(files_.front(), cv::IMREAD_UNCHANGED);
    if (first.empty()) throw TrackingError(files_.front() + ": cannot read image");
    size_ = first.size();
  }
  bool read(Frame& f) override {
    if (next_ >= files_.size()) return false;
    const std::string& path = files_[next_++];
    f.error.clear();
    cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
    if (img.empty()) {
      f.gray.release();
      f.marks.release();
      f.error = "cannot read image " + fs::path(path).filename().string();
    } else if (img.size() != size_) {
      f.gray.release();
      f.marks.release();
      f.error = "image size differs from the first image";
    } else {
      to_gray(img, f.gray, f.marks);
    }
    return true;
  }
  double container_fps() const override { return 0.0; }
  int frame_count() const override { return static_cast<int>(files_.size()); }
  cv::Size size() const override { return size_; }
  bool is_video() const override { return false; }

 private:
  std::vector<std::string> files_;
  std::size_t next_ = 0;
  cv::Size size_;
};

}  // namespace

std::unique_ptr<FrameSource> FrameSource::open(const std::string& input) {
  std::vector<std::string> files;
  bool pattern = input.find_first_of("*?[") != std::string::npos;
  if (pattern) {
    fs::path p(input);
    fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    std::string glob = p.filename().string();
    if (!fs::is_directory(dir)) throw TrackingError(input + ": folder " + dir.string() + " does not exist");
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && fnmatch(glob.c_str(), e.path().filename().c_str(), 0) == 0)
        files.push_back(e.path().string());
    if (files.empty()) throw TrackingError(input + ": no files match the pattern");
  } else if (fs::is_directory(input)) {
    for (const auto& e : fs::directory_iterator(input))
      if (e.is_regular_file() && is_image_name(e.path().string())) files.push_back(e.path().string());
    if (files.empty()) throw TrackingError(input + ": folder has no images (png, tif, jpg, bmp)");
  } else {
    if (!fs::exists(input)) throw TrackingError(input + ": no such file");
    try {
      return detail::open_libav(input);
    } catch (const TrackingError&) {
      return std::make_unique<VideoSource>(input);  // OpenCV's reader as the fallback
    }
  }
  std::sort(files.begin(), files.end(), natural_less);
  return std::make_unique<ImageSequence>(input, std::move(files));
}

bool is_image_name(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".png" || e == ".tif" || e == ".tiff" || e == ".jpg" || e == ".jpeg" || e == ".bmp" ||
         e == ".pgm" || e == ".ppm";
}

}  // namespace koi::tracking
