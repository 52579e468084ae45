add_executable(test_kinematics test_model.cpp test_eq1.cpp test_angles.cpp test_body.cpp test_formats.cpp test_fit_draws.cpp)
target_link_libraries(test_kinematics PRIVATE koi_kinematics GTest::gtest_main)
target_compile_definitions(test_kinematics PRIVATE KOI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtest_discover_tests(test_kinematics TEST_PREFIX "kinematics." DISCOVERY_TIMEOUT 60)
