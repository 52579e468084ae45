# FFmpeg's libraries for decoding straight to grey (OpenCV's reader is the fallback).
pkg_check_modules(KOI_LIBAV REQUIRED IMPORTED_TARGET libavformat libavcodec libavutil libswscale)
find_package(Threads REQUIRED)

add_library(koi_tracking
  src/frame_source.cpp
  src/libav_source.cpp
  src/segmentation.cpp
  src/clip_model.cpp
  src/frame_tracker.cpp
  src/midline.cpp
  src/orient.cpp
  src/track.cpp
  src/overlay.cpp)
target_include_directories(koi_tracking PUBLIC include PRIVATE src)
target_link_libraries(koi_tracking
  PUBLIC koi_kinematics opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_videoio PkgConfig::KOI_LIBAV Threads::Threads)
