cmake_minimum_required(VERSION 3.25)
project(koi VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(KOI_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(KOI_BUILD_TESTS "Build the tests" ON)
option(KOI_BUILD_BENCH "Build the benchmarks" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
if(KOI_SANITIZE)
  # -fno-sanitize-recover: undefined behaviour aborts the test like an ASan error, instead of a
  # message in the output of a test that still passes.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Eigen stops trusting malloc's alignment under ASan (__SANITIZE_ADDRESS__) and switches to its
  # own offset allocation, while Debian's libceres, built without ASan, frees Eigen buffers with
  # plain free(): an ASan "bad-free" inside ceres::Covariance. Keep the library's allocation rule.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(Ceres 2 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

# Where tests find the real recordings made by others (never copied into the repo).
set(KOI_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data/real" CACHE PATH "Real fish recordings")

# One library per folder, in the order data flows (docs/ARCHITECTURE.md).
set(KOI_MODULES kinematics render tracking fitting solver uncertainty swimmer report study)
foreach(m IN LISTS KOI_MODULES)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/CMakeLists.txt)
    add_subdirectory(${m})
  endif()
endforeach()
add_subdirectory(app)

if(KOI_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  foreach(m IN LISTS KOI_MODULES ITEMS app)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/${m}/CMakeLists.txt)
      add_subdirectory(tests/${m})
    endif()
  endforeach()
  include(tests/fuzz/fuzz_tests.cmake)
endif()

if(KOI_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  foreach(m IN LISTS KOI_MODULES)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/${m}/CMakeLists.txt)
      add_subdirectory(bench/${m})
    endif()
  endforeach()
endif()
