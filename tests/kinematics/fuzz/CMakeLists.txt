# The libFuzzer targets of the readers in kinematics/ (case JSON, midline JSON and CSV), a project
# of its own because they need clang (-fsanitize=fuzzer,address,undefined) while koi builds with
# GCC; tests/kinematics/CMakeLists.txt builds it as an ExternalProject and runs each target.
cmake_minimum_required(VERSION 3.25)
project(koi_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)

set(KOI_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../../..)
# Any undefined behaviour stops the run, as a crash does.
add_compile_options(-O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all)
add_library(koi_kinematics_fuzz STATIC ${KOI_ROOT}/kinematics/src/formats.cpp
            ${KOI_ROOT}/kinematics/src/envelopes.cpp ${KOI_ROOT}/kinematics/src/deforming_body.cpp)
target_include_directories(koi_kinematics_fuzz PUBLIC ${KOI_ROOT}/kinematics/include)
target_link_libraries(koi_kinematics_fuzz PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
foreach(t case midlines)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE koi_kinematics_fuzz)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
