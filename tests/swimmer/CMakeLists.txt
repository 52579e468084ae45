add_executable(koi_swimmer_tests
  test_cycle_averages.cpp
  test_added_mass.cpp
  test_fish_body.cpp
  test_simulate.cpp
  test_checks.cpp
  test_verify.cpp
  test_ensemble.cpp)
target_link_libraries(koi_swimmer_tests PRIVATE koi_swimmer GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(koi_swimmer_tests PRIVATE
  KOI_CASES_DIR="${CMAKE_SOURCE_DIR}/data/cases"
  KOI_SHARED_DATA_DIR="${KOI_SHARED_DATA_DIR}")
gtest_discover_tests(koi_swimmer_tests TEST_PREFIX "swimmer." DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")

# koi simulate killed with SIGKILL and resumed (test_crash_resume.cpp): a few kills on a coarse
# grid by default, twelve on a finer one under the label `heavy`.
foreach(t koi_swimmer_crash_tests koi_swimmer_crash_heavy_tests)
  add_executable(${t} test_crash_resume.cpp)
  target_link_libraries(${t} PRIVATE koi_kinematics GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(${t} PRIVATE KOI_BIN="$<TARGET_FILE:koi>" KOI_CASES_DIR="${CMAKE_SOURCE_DIR}/data/cases")
  add_dependencies(${t} koi)
endforeach()
target_compile_definitions(koi_swimmer_crash_heavy_tests PRIVATE KOI_CRASH_HEAVY)
gtest_discover_tests(koi_swimmer_crash_tests TEST_PREFIX "swimmer." DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
gtest_discover_tests(koi_swimmer_crash_heavy_tests TEST_PREFIX "swimmer.heavy." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS heavy TIMEOUT 1800 ENVIRONMENT "OMP_WAIT_POLICY=passive")

# The self-propelled swimmer's U_a pinned at stated grids (carling 64/96/128, HT 96/128 cells/L)
# and its convergence: minutes of one core, so label `heavy` (test_speed_regression.cpp).
add_executable(koi_swimmer_speed_tests test_speed_regression.cpp)
target_link_libraries(koi_swimmer_speed_tests PRIVATE koi_swimmer GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(koi_swimmer_speed_tests PRIVATE KOI_CASES_DIR="${CMAKE_SOURCE_DIR}/data/cases")
gtest_discover_tests(koi_swimmer_speed_tests TEST_PREFIX "swimmer.heavy." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS heavy TIMEOUT 1800 ENVIRONMENT "OMP_WAIT_POLICY=passive")
