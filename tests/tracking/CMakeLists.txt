# Default tests stay fast (a few seconds in Release); the rendered-video accuracy suite renders
# its own videos at test time.
set(KOI_TRACKING_TESTS test_tracking_real.cpp test_tracking_inputs.cpp test_tracking_outputs.cpp
  test_tracking_larva.cpp)
if(TARGET koi_render)
  list(APPEND KOI_TRACKING_TESTS test_tracking_rendered.cpp)
endif()
add_executable(koi_tracking_tests ${KOI_TRACKING_TESTS})
target_link_libraries(koi_tracking_tests PRIVATE koi_tracking opencv_imgproc opencv_imgcodecs opencv_videoio
  GTest::gtest_main)
if(TARGET koi_render)
  target_link_libraries(koi_tracking_tests PRIVATE koi_render)
endif()
target_compile_definitions(koi_tracking_tests PRIVATE KOI_SHARED_DATA_DIR="${KOI_SHARED_DATA_DIR}"
  KOI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(koi_tracking_tests TEST_PREFIX "tracking." DISCOVERY_TIMEOUT 60)
