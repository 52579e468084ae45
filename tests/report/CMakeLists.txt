add_executable(koi_report_tests test_metrics.cpp test_plot.cpp test_report.cpp test_uncertainty_view.cpp
               test_ensemble_view.cpp test_fit_notes.cpp)
target_link_libraries(koi_report_tests PRIVATE koi_report koi_kinematics opencv_imgcodecs opencv_imgproc GTest::gtest_main)
gtest_discover_tests(koi_report_tests TEST_PREFIX "report." DISCOVERY_TIMEOUT 60)

# Headless Chromium opens the report of the synthetic run: no console errors, every image
# decoded, and a screenshot of the first screen kept in chromium/ (skips without chromium).
add_executable(koi_report_fixture report_fixture.cpp)
target_link_libraries(koi_report_fixture PRIVATE koi_kinematics opencv_imgcodecs opencv_imgproc)
if(TARGET koi)
  add_test(NAME report.chromium
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/chromium_check.sh $<TARGET_FILE:koi_report_fixture>
                   $<TARGET_FILE:koi> ${CMAKE_CURRENT_BINARY_DIR}/chromium)
  set_tests_properties(report.chromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  add_test(NAME report.cli_errors
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh $<TARGET_FILE:koi> ${CMAKE_CURRENT_BINARY_DIR}/cli_errors)
  set_tests_properties(report.cli_errors PROPERTIES TIMEOUT 60)
endif()
