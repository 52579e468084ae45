// Internal: sub-pixel midline of one blob (tracking/src/midline.cpp).
#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace koi::tracking::detail {

// Contrast of the fish against the background at any sub-pixel position of the full image:
// dark fish (bg - I) / bg, light fish (I - bg) / (255 - bg). Bilinear in both images.
struct ContrastSampler {
  const cv::Mat* gray = nullptr;  // CV_8U, full resolution
  const cv::Mat* background = nullptr;  // CV_32F, full resolution or shrunk by bg_factor
  double bg_factor = 1.0;  // full-resolution pixels per background pixel
  bool dark = true;

  bool inside(double x, double y) const {
    return x >= 0.0 && y >= 0.0 && x <= gray->cols - 1.0 && y <= gray->rows - 1.0;
  }
  double operator()(double x, double y) const;
};

struct MidlineResult {
  std::vector<cv::Point2d> points;  // n points, equal arc length, end A first
  std::vector<double> half_width_px;
  double length_px = 0.0;
  double valid_fraction = 0.0;  // normal rays that found both edges
  bool touches_edge = false;    // a tip search left the image
};

// blob: CV_8U mask (non-zero = blob) in the shrunk image whose pixel (0,0) is the full-image
// area starting at `origin` (full px), `factor` full pixels per blob pixel. The midline is
// refined on `contrast` with the outline at `edge_level`. Returns false with `why` set when no
// midline can be made.
bool extract_midline(const cv::Mat& blob, cv::Point origin, int factor, const ContrastSampler& contrast,
                     double edge_level, int n_points, MidlineResult& out, std::string& why);

// Median contrast along the middle of a crude centre line (the fish's own contrast).
double fish_contrast(const cv::Mat& blob, cv::Point origin, int factor, const ContrastSampler& contrast);

// What a ridge follower saw beyond the end of a segmented body (see follow_ridge).
struct RidgeResult {
  std::vector<cv::Point2d> points;  // after `start`, in order, ending at the last ridge point seen
  std::vector<double> half_width_px;
  double seen_px = 0.0;    // arc length along which the ridge was seen
  double hidden_px = 0.0;  // arc length crossed under marks (no evidence either way)
};

// Follows a thin tail (a larva's fin fold, 1-2 px wide and fainter than the segmentation
// threshold) from `start` heading `dir`, one pixel per step, re-centred on the sub-pixel peak
// of each cross-section of the contrast, until the ridge fades: more than a couple of pixels
// where the peak is below `level` or does not stand out from its sides. Pixels where `marks`
// (CV_8U, full resolution, may be empty) is set are crossed straight, without being taken as
// evidence, up to a mark's width; the tip is the last ridge point seen outside them.
RidgeResult follow_ridge(const ContrastSampler& f, const cv::Mat& marks, cv::Point2d start, cv::Point2d dir,
                         double level, double max_len);

// Resamples a polyline to n points equally spaced in arc length (also interpolating `values`
// when given); returns the length.
double resample(const std::vector<cv::Point2d>& in, const std::vector<double>* values, int n,
                std::vector<cv::Point2d>& out, std::vector<double>* out_values);

}  // namespace koi::tracking::detail
