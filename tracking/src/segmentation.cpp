// Image-wide segmentation steps, all on an image shrunk by the clip's coarse factor: the fish
// stays several pixels wide there, which is what makes hundreds of frames per second possible.
#include "segmentation.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace koi::tracking::detail {

// Cropping to a multiple of k first keeps OpenCV on its fast integer-factor area path, several
// times faster than the general one, and makes the coordinate mapping exact.
void shrink(const cv::Mat& in, int k, cv::Mat& out) {
  if (k <= 1) {
    out = in;
    return;
  }
  cv::Size sz(std::max(1, in.cols / k), std::max(1, in.rows / k));
  cv::Mat crop = in(cv::Rect(0, 0, std::min(in.cols, sz.width * k), std::min(in.rows, sz.height * k)));
  cv::resize(crop, out, sz, 0, 0, cv::INTER_AREA);
}

double otsu_contrast(const cv::Mat& contrast) {
  cv::Mat u8;
  contrast.convertTo(u8, CV_8U, 255.0);  // saturates: negative contrast -> 0
  cv::Mat dummy;
  return cv::threshold(u8, dummy, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU) / 255.0;
}

void flat_background(const cv::Mat& small, bool dark, double fish_width_small, cv::Mat& bg) {
  int b = std::max(1, static_cast<int>(std::lround(fish_width_small / 2.5)));
  cv::Mat tiny;
  shrink(small, b, tiny);
  double w_tiny = fish_width_small * tiny.cols / small.cols;
  int k = 2 * static_cast<int>(std::ceil(w_tiny)) + 3;
  cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, {k, k});
  cv::Mat closed;
  cv::morphologyEx(tiny, closed, dark ? cv::MORPH_CLOSE : cv::MORPH_OPEN, kernel);
  cv::blur(closed, closed, {3, 3});
  cv::Mat f;
  closed.convertTo(f, CV_32F);
  if (f.size() != small.size()) cv::resize(f, bg, small.size(), 0, 0, cv::INTER_LINEAR);
  else bg = f;
}

int static_window(double fish_width_small) {
  return 2 * static_cast<int>(std::lround(7.5 * std::max(fish_width_small, 1.0))) + 1;
}

void local_mean(const cv::Mat& in, int window, cv::Mat& out) {
  cv::blur(in, out, {window, window}, {-1, -1}, cv::BORDER_REFLECT);
}

void static_background(const cv::Mat& small, const cv::Mat& static_small, const cv::Mat& static_mean, bool dark,
                       double fish_width_small, cv::Mat& bg, StaticScratch& tmp) {
  flat_background(small, dark, fish_width_small, tmp.flat);
  // Light that changes (a stimulus darkening the arena, a lamp flickering) is followed by the
  // ratio of the frame's and the static image's local means over many fish widths, where the
  // fish itself is a few per cent of the area.
  const int window = static_window(fish_width_small);
  small.convertTo(tmp.frame, CV_32F);
  local_mean(tmp.frame, window, tmp.mean_frame);
  cv::divide(tmp.mean_frame, cv::max(static_mean, 1.0f), tmp.gain);
  cv::multiply(static_small, tmp.gain, tmp.scaled);
  if (dark) cv::min(tmp.flat, tmp.scaled, bg);
  else cv::max(tmp.flat, tmp.scaled, bg);
}

void model_background(const ClipModel& m, const cv::Mat& small, int k, double fish_width_small, cv::Mat& bg) {
  if (!m.median_background.empty()) {
    shrink(m.median_background, k, bg);
  } else if (!m.static_background.empty()) {
    cv::Mat st, st_mean;
    shrink(m.static_background, k, st);
    local_mean(st, static_window(fish_width_small), st_mean);
    StaticScratch tmp;
    static_background(small, st, st_mean, m.dark_fish, fish_width_small, bg, tmp);
  } else {
    flat_background(small, m.dark_fish, fish_width_small, bg);
  }
}

void contrast_image(const cv::Mat& small, const cv::Mat& bg, bool dark, cv::Mat& out) {
  cv::Mat s;
  small.convertTo(s, CV_32F);
  if (dark) {
    cv::Mat den = cv::max(bg, 1.0f);
    cv::divide(bg - s, den, out);
  } else {
    cv::Mat den = cv::max(255.0f - bg, 1.0f);
    cv::divide(s - bg, den, out);
  }
}

std::vector<Blob> find_blobs(const cv::Mat& contrast, double threshold, const cv::Mat& roi_small, cv::Mat& labels) {
  cv::Mat bin = contrast > threshold;
  if (!roi_small.empty()) bin &= roi_small;
  cv::Mat stats, centroids;
  int n = cv::connectedComponentsWithStats(bin, labels, stats, centroids, 8, CV_32S);
  std::vector<Blob> blobs(std::max(n - 1, 0));
  for (int i = 1; i < n; ++i) {
    Blob& b = blobs[i - 1];
    b.label = i;
    b.box = {stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
             stats.at<int>(i, cv::CC_STAT_WIDTH), stats.at<int>(i, cv::CC_STAT_HEIGHT)};
    b.area = stats.at<int>(i, cv::CC_STAT_AREA);
    b.centroid = {centroids.at<double>(i, 0), centroids.at<double>(i, 1)};
    b.touches_border = b.box.x == 0 || b.box.y == 0 || b.box.br().x == contrast.cols ||
                       b.box.br().y == contrast.rows;
  }
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const float* c = contrast.ptr<float>(y);
    for (int x = 0; x < labels.cols; ++x)
      if (l[x] > 0) blobs[l[x] - 1].sum_contrast += c[x];
  }
  return blobs;
}

double blob_width(const cv::Mat& mask) {
  cv::Mat padded, dt;
  cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
  cv::distanceTransform(padded, dt, cv::DIST_L2, 3);
  double mx = 0;
  cv::minMaxLoc(dt, nullptr, &mx);
  return 2.0 * mx;
}

void percentile_image(const std::vector<cv::Mat>& frames, double q, cv::Mat& out) {
  const int n = static_cast<int>(frames.size());
  const int rank = std::clamp(static_cast<int>(std::lround(q * (n - 1))), 0, n - 1);
  if (rank == 0 || rank == n - 1) {  // the extremes need no sorting: whole-image min/max
    cv::Mat acc = frames[0].clone();
    for (int k = 1; k < n; ++k) {
      if (rank == 0) cv::min(acc, frames[k], acc);
      else cv::max(acc, frames[k], acc);
    }
    acc.convertTo(out, CV_32F);
    return;
  }
  out.create(frames[0].size(), CV_32F);
  std::vector<uchar> v(n);
  for (int y = 0; y < out.rows; ++y) {
    float* o = out.ptr<float>(y);
    for (int x = 0; x < out.cols; ++x) {
      for (int k = 0; k < n; ++k) v[k] = frames[k].ptr<uchar>(y)[x];
      std::nth_element(v.begin(), v.begin() + rank, v.end());
      o[x] = v[rank];
    }
  }
}

}  // namespace koi::tracking::detail
