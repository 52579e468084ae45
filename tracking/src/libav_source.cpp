// Video input straight from FFmpeg's libraries. OpenCV's VideoCapture converts every frame to
// BGR and we then convert it back to grey; decoding to YUV and taking the luma plane skips
// both conversions, which is most of the decode cost for MJPEG at 640x512. A packet that fails
// to decode becomes a flagged frame instead of disappearing.
#include "libav_source.hpp"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cstdlib>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace koi::tracking::detail {
namespace {

bool is_planar_yuv(AVPixelFormat f, bool& full_range) {
  switch (f) {
    case AV_PIX_FMT_YUVJ420P: case AV_PIX_FMT_YUVJ422P: case AV_PIX_FMT_YUVJ444P:
      full_range = true;
      return true;
    case AV_PIX_FMT_YUV420P: case AV_PIX_FMT_YUV422P: case AV_PIX_FMT_YUV444P: case AV_PIX_FMT_NV12:
    case AV_PIX_FMT_NV21:
      full_range = false;
      return true;
    case AV_PIX_FMT_GRAY8:
      full_range = true;
      return true;
    default:
      return false;
  }
}

// Marks drawn in colour over a grey picture (a tracker's dots, a projected stimulus) from the
// chroma planes: the spread max(R,G,B) - min(R,G,B) that the pixel's chroma gives (BT.601).

void chroma_marks(const AVFrame* frame, AVPixelFormat fmt, bool full_range, cv::Mat& marks) {
  const AVPixFmtDescriptor* d = av_pix_fmt_desc_get(fmt);
  marks.release();
  if (!d || d->nb_components < 3 || (d->flags & AV_PIX_FMT_FLAG_RGB) || fmt == AV_PIX_FMT_NV12 ||
      fmt == AV_PIX_FMT_NV21)
    return;
  const int cw = AV_CEIL_RSHIFT(frame->width, d->log2_chroma_w), ch = AV_CEIL_RSHIFT(frame->height, d->log2_chroma_h);
  // Grey video (most of it) is ruled out with OpenCV's vectorised operations first: a spread
  // above kMarkSpread needs |U - 128| + |V - 128| of at least 12 (the largest weight is 1.8).
  // A per-pixel pass over 1920x1080's chroma halved the decoding rate of grey MJPEG.
  cv::Mat u_plane(ch, cw, CV_8U, frame->data[1], frame->linesize[1]);
  cv::Mat v_plane(ch, cw, CV_8U, frame->data[2], frame->linesize[2]);
  cv::Mat du_abs, dv_abs;
  cv::absdiff(u_plane, cv::Scalar(128), du_abs);
  cv::absdiff(v_plane, cv::Scalar(128), dv_abs);
  cv::add(du_abs, dv_abs, du_abs);  // saturating
  double most = 0;
  cv::minMaxLoc(du_abs, nullptr, &most);
  if (most < 12) return;
  // Limited-range chroma spans 224 levels, full range 255; spread scaled to 8-bit RGB, x1024.
  const int scale = full_range ? 1024 : 1024 * 255 / 224;
  cv::Mat small(ch, cw, CV_8U, cv::Scalar(0));
  bool any = false;
  for (int y = 0; y < ch; ++y) {
    const uint8_t* u = frame->data[1] + y * frame->linesize[1];
    const uint8_t* v = frame->data[2] + y * frame->linesize[2];
    uchar* o = small.ptr<uchar>(y);
    for (int x = 0; x < cw; ++x) {
      const int du = u[x] - 128, dv = v[x] - 128;
      if (std::abs(du) + std::abs(dv) < 8) continue;  // grey: most pixels of most videos
      // R - Y, G - Y, B - Y in units of 1/1024.
      const int r = 1436 * dv, g = -352 * du - 731 * dv, b = 1815 * du;
      const long spread = static_cast<long>(std::max({r, g, b}) - std::min({r, g, b})) * scale / 1024;
      if (spread > kMarkSpread * 1024L) o[x] = 255, any = true;
    }
  }
  if (any) cv::resize(small, marks, {frame->width, frame->height}, 0, 0, cv::INTER_NEAREST);
}

class LibavSource final : public FrameSource {
 public:
  explicit LibavSource(const std::string& path) {
    try {
      init(path);
    } catch (...) {
      release();
      throw;
    }
  }
  ~LibavSource() override { release(); }

  void init(const std::string& path) {
    name_ = path;
    if (avformat_open_input(&fmt_, path.c_str(), nullptr, nullptr) < 0)
      throw TrackingError(path + ": cannot open as a video (not a video file, or corrupt)");
    if (avformat_find_stream_info(fmt_, nullptr) < 0) throw TrackingError(path + ": no readable stream");
    const AVCodec* codec = nullptr;
    stream_ = av_find_best_stream(fmt_, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (stream_ < 0 || !codec) throw TrackingError(path + ": no video stream FFmpeg can decode");
    AVStream* st = fmt_->streams[stream_];
    ctx_ = avcodec_alloc_context3(codec);
    avcodec_parameters_to_context(ctx_, st->codecpar);
    // The caller decodes on its own thread next to the tracker; FFmpeg's own threads would only
    // compete for the same cores.
    ctx_->thread_count = 2;
    ctx_->thread_type = FF_THREAD_FRAME;
    if (avcodec_open2(ctx_, codec, nullptr) < 0) throw TrackingError(path + ": cannot open the video decoder");
    AVRational r = av_guess_frame_rate(fmt_, st, nullptr);
    fps_ = r.num > 0 && r.den > 0 ? av_q2d(r) : 0.0;
    count_ = st->nb_frames > 0 ? static_cast<int>(st->nb_frames) : -1;
    announced_ = count_;  // only a count the container states can show that frames are missing
    if (count_ < 0 && fmt_->duration > 0 && fps_ > 0)
      count_ = static_cast<int>(fmt_->duration / double(AV_TIME_BASE) * fps_ + 0.5);
    size_ = {ctx_->width, ctx_->height};
    if (size_.width <= 0 || size_.height <= 0) throw TrackingError(path + ": video has no frame size");
    pkt_ = av_packet_alloc();
    frame_ = av_frame_alloc();
    uchar* l = lut_.ptr();
    for (int i = 0; i < 256; ++i) l[i] = cv::saturate_cast<uchar>((i - 16) * 255.0 / 219.0);
  }
  void release() {
    if (sws_) sws_freeContext(sws_);
    sws_ = nullptr;
    av_frame_free(&frame_);
    av_packet_free(&pkt_);
    avcodec_free_context(&ctx_);
    avformat_close_input(&fmt_);
  }

  bool read(Frame& f) override {
    f.error.clear();
    while (true) {
      int r = avcodec_receive_frame(ctx_, frame_);
      if (r == 0) {
        convert(f.gray, f.marks);
        ++read_;
        return true;
      }
      if (r == AVERROR_EOF) break;
      if (r != AVERROR(EAGAIN)) {
        ++read_;
        f.gray.release();
        f.marks.release();
        f.error = "not decodable (corrupt frame)";
        return true;
      }
      if (flushed_) break;
      r = av_read_frame(fmt_, pkt_);
      if (r < 0) {  // end of file (or a truncated one): drain the decoder
        avcodec_send_packet(ctx_, nullptr);
        flushed_ = true;
        continue;
      }
      if (pkt_->stream_index == stream_) {
        int s = avcodec_send_packet(ctx_, pkt_);
        av_packet_unref(pkt_);
        if (s < 0 && s != AVERROR(EAGAIN)) {
          ++read_;
          f.gray.release();
          f.marks.release();
          f.error = "not decodable (corrupt frame)";
          return true;
        }
      } else {
        av_packet_unref(pkt_);
      }
    }
    // Frames the container announced but the file does not hold (see frame_source.cpp).
    if (announced_ > 0 && read_ < announced_ - 1) {
      ++read_;
      f.gray.release();
      f.marks.release();
      f.error = kMissingFrameError;
      return true;
    }
    return false;
  }
  double container_fps() const override { return fps_; }
  int frame_count() const override { return count_; }
  cv::Size size() const override { return size_; }
  bool is_video() const override { return true; }

 private:
  void convert(cv::Mat& gray, cv::Mat& marks) {
    const int w = frame_->width, h = frame_->height;
    auto fmt = static_cast<AVPixelFormat>(frame_->format);
    bool full = false;
    marks.release();
    if (is_planar_yuv(fmt, full)) {
      if (frame_->color_range == AVCOL_RANGE_JPEG) full = true;
      chroma_marks(frame_, fmt, full, marks);
      cv::Mat y(h, w, CV_8U, frame_->data[0], frame_->linesize[0]);
      if (full) y.copyTo(gray);
      else cv::LUT(y, lut_, gray);  // limited range 16..235 to 0..255, as OpenCV's BGR would be
      return;
    }
    sws_ = sws_getCachedContext(sws_, w, h, fmt, w, h, AV_PIX_FMT_GRAY8, SWS_POINT, nullptr, nullptr, nullptr);
    gray.create(h, w, CV_8U);
    uint8_t* dst[4] = {gray.data, nullptr, nullptr, nullptr};
    int dst_stride[4] = {static_cast<int>(gray.step), 0, 0, 0};
    sws_scale(sws_, frame_->data, frame_->linesize, 0, h, dst, dst_stride);
  }

  AVFormatContext* fmt_ = nullptr;
  AVCodecContext* ctx_ = nullptr;
  AVPacket* pkt_ = nullptr;
  AVFrame* frame_ = nullptr;
  SwsContext* sws_ = nullptr;
  int stream_ = -1;
  double fps_ = 0;
  int count_ = -1, announced_ = -1, read_ = 0;
  bool flushed_ = false;
  cv::Size size_;
  cv::Mat lut_ = cv::Mat(1, 256, CV_8U);
};

}  // namespace

std::unique_ptr<FrameSource> open_libav(const std::string& path) { return std::make_unique<LibavSource>(path); }

}  // namespace koi::tracking::detail
