find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
add_executable(koi_solver_tests
  test_taylor_green.cpp
  test_cylinder.cpp
  test_checkpoint.cpp
  test_window.cpp
  test_outputs.cpp
  test_reference_data.cpp
  test_validation_references.cpp
  test_impulsive.cpp
  test_poisson.cpp
  test_refined_poisson.cpp
  test_refined_taylor_green.cpp
  test_refined_window.cpp
  test_refined_bodies.cpp
  test_taylor_green_gci.cpp)
target_link_libraries(koi_solver_tests PRIVATE koi_solver koi_uncertainty opencv_imgcodecs nlohmann_json::nlohmann_json
                      GTest::gtest_main)
# test_poisson.cpp and test_refined_poisson.cpp check the solver's internal Poisson solve directly.
target_include_directories(koi_solver_tests PRIVATE ${CMAKE_SOURCE_DIR}/solver/src)
target_compile_definitions(koi_solver_tests PRIVATE KOI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(koi_solver_tests TEST_PREFIX "solver." DISCOVERY_TIMEOUT 60)

# Full-resolution benchmark cases: minutes to hours, label `heavy`.
add_executable(koi_solver_heavy_tests test_heavy.cpp)
target_link_libraries(koi_solver_heavy_tests PRIVATE koi_solver GTest::gtest_main)
gtest_discover_tests(koi_solver_heavy_tests TEST_PREFIX "solver.heavy." DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS heavy TIMEOUT 20000)
