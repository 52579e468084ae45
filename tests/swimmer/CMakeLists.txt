add_executable(koi_swimmer_tests
  test_cycle_averages.cpp
  test_added_mass.cpp
  test_fish_body.cpp
  test_simulate.cpp
  test_checks.cpp)
target_link_libraries(koi_swimmer_tests PRIVATE koi_swimmer GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(koi_swimmer_tests PRIVATE
  KOI_CASES_DIR="${CMAKE_SOURCE_DIR}/data/cases"
  KOI_SHARED_DATA_DIR="${KOI_SHARED_DATA_DIR}")
gtest_discover_tests(koi_swimmer_tests TEST_PREFIX "swimmer." DISCOVERY_TIMEOUT 60
  PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
