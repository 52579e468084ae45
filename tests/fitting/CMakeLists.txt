set(KOI_FITTING_TEST_SOURCES test_model.cpp test_costs.cpp test_fit.cpp test_inputs.cpp test_batch.cpp test_real.cpp
    test_trackers.cpp test_bout_kinematics.cpp test_flow.cpp)
add_executable(koi_fitting_tests ${KOI_FITTING_TEST_SOURCES})
# The 20-seed coverage statistics and the 200-bout batch: minutes, so CTest label "heavy".
add_executable(koi_fitting_heavy_tests test_fit.cpp test_batch.cpp)
target_compile_definitions(koi_fitting_heavy_tests PRIVATE KOI_FITTING_HEAVY)
foreach(t koi_fitting_tests koi_fitting_heavy_tests)
  target_link_libraries(${t} PRIVATE koi_fitting GTest::gtest_main)
  target_compile_definitions(${t} PRIVATE KOI_SHARED_DATA_DIR="${KOI_SHARED_DATA_DIR}" KOI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()
# test_costs.cpp compares the fit's cost functions with Ceres' own automatic differentiation.
target_link_libraries(koi_fitting_tests PRIVATE Ceres::ceres)
gtest_discover_tests(koi_fitting_tests TEST_PREFIX "fitting." DISCOVERY_TIMEOUT 60)
gtest_discover_tests(koi_fitting_heavy_tests TEST_PREFIX "fitting.heavy." DISCOVERY_TIMEOUT 60 PROPERTIES LABELS heavy)

# koi fit FOLDER killed with SIGKILL and run again (test_batch_crash.cpp): needs the koi program.
add_executable(koi_fitting_crash_tests test_batch_crash.cpp)
target_link_libraries(koi_fitting_crash_tests PRIVATE koi_fitting GTest::gtest_main)
target_compile_definitions(koi_fitting_crash_tests PRIVATE KOI_BIN="$<TARGET_FILE:koi>" KOI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(koi_fitting_crash_tests koi)
gtest_discover_tests(koi_fitting_crash_tests TEST_PREFIX "fitting." DISCOVERY_TIMEOUT 60)
