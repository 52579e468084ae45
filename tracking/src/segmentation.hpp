// Internal: the image-wide steps shared by the clip model and the per-frame tracker, all on an
// image shrunk by an integer factor (tracking/src/segmentation.cpp).
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "koi/tracking.hpp"

namespace koi::tracking::detail {

struct Blob {
  int label = 0;
  cv::Rect box;  // coarse pixels
  int area = 0;
  double sum_contrast = 0;
  cv::Point2d centroid;
  bool touches_border = false;
  double score = 0;
};

// Shrinks by an integer factor k (pixel i of the result averages full pixels k i .. k i + k - 1).
void shrink(const cv::Mat& in, int k, cv::Mat& out);

double otsu_contrast(const cv::Mat& contrast);

// Background of a uniform or backlit scene: a morphological closing (opening for a light fish)
// wider than the fish removes it and keeps slow light changes and vignettes.
void flat_background(const cv::Mat& small, bool dark, double fish_width_small, cv::Mat& bg);

// Static-camera background of one shrunk frame: the learnt static image scaled by the frame's
// local brightness (relative to the static image's, over many fish widths), and per pixel whichever of it and the flat background leaves the
// smaller contrast (static structures vanish in the first, moving large stimuli and local
// light changes in the second). static_small: the static image shrunk like `small`;
// static_mean: local_mean(static_small, static_window(fish_width_small)), constant per clip.
struct StaticScratch {  // reused between frames: no allocation per frame
  cv::Mat flat, frame, mean_frame, gain, scaled;
};
int static_window(double fish_width_small);
void local_mean(const cv::Mat& in, int window, cv::Mat& out);
void static_background(const cv::Mat& small, const cv::Mat& static_small, const cv::Mat& static_mean, bool dark,
                       double fish_width_small, cv::Mat& bg, StaticScratch& tmp);

// Background of a shrunk frame (factor k) under the model: median, static or flat.
void model_background(const ClipModel& m, const cv::Mat& small, int k, double fish_width_small, cv::Mat& bg);

// Contrast = (bg − I)/bg for a dark fish, (I − bg)/(255 − bg) for a light one.
void contrast_image(const cv::Mat& small, const cv::Mat& bg, bool dark, cv::Mat& out);

std::vector<Blob> find_blobs(const cv::Mat& contrast, double threshold, const cv::Mat& roi_small, cv::Mat& labels);

inline cv::Mat blob_mask(const cv::Mat& labels, const Blob& b) { return labels(b.box) == b.label; }

// Rough full width of a blob (its pixels) from its distance transform.
double blob_width(const cv::Mat& mask);

// Per-pixel rank statistic of 8-bit frames (q = 0.5: the median; q = 0.8: the value that 80 %
// of the frames are at or below), CV_32F.
void percentile_image(const std::vector<cv::Mat>& frames, double q, cv::Mat& out);

}  // namespace koi::tracking::detail
