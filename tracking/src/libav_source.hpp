// Internal: video input through FFmpeg's libraries directly (libav_source.cpp).
#pragma once

#include <memory>
#include <string>

#include "koi/tracking.hpp"

namespace koi::tracking::detail {

// Frame::marks: pixels whose colour spread max(R,G,B) - min(R,G,B) exceeds this, in 8-bit RGB
// units. A grey fish and its background stay below 20 even next to a mark (compression
// rings); the marks of the real larval clips reach 35-120.
inline constexpr int kMarkSpread = 30;

// Throws TrackingError naming the file when it cannot be opened as a video.
std::unique_ptr<FrameSource> open_libav(const std::string& path);

}  // namespace koi::tracking::detail
