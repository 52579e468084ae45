# koi_tracking_bench: frames per second of koi track on rendered 640x512, 1024x1024 and 1920x1080 videos
# (decode, processing and end to end measured separately). Needs koi_render for the videos.
if(TARGET koi_render)
  add_executable(koi_tracking_bench tracking_bench.cpp)
  target_link_libraries(koi_tracking_bench PRIVATE koi_tracking koi_render opencv_core opencv_videoio)
  target_compile_definitions(koi_tracking_bench PRIVATE KOI_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    KOI_SHARED_DATA_DIR="${KOI_SHARED_DATA_DIR}")
endif()
