# The libFuzzer targets of koi's readers: case JSON and midlines JSON/CSV (kinematics/), the
# tracker files (fitting/: DeepLabCut and SLEAP CSV, long CSV, through read_recording), the
# pickle reader behind DeepLabCut's HDF5 column index, and the study spec (study/). A project of
# its own because it needs clang (-fsanitize=fuzzer,address,undefined) while koi builds with GCC;
# tests/fuzz/fuzz_tests.cmake builds it as an ExternalProject and runs each target.
cmake_minimum_required(VERSION 3.25)
project(koi_fuzz LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)

set(KOI_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
# Any undefined behaviour stops the run, as a crash does.
add_compile_options(-O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all)
add_library(koi_kinematics_fuzz STATIC ${KOI_ROOT}/kinematics/src/formats.cpp
            ${KOI_ROOT}/kinematics/src/envelopes.cpp ${KOI_ROOT}/kinematics/src/deforming_body.cpp)
target_include_directories(koi_kinematics_fuzz PUBLIC ${KOI_ROOT}/kinematics/include)
target_link_libraries(koi_kinematics_fuzz PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
# The tracker-file readers only (no Ceres): what read_recording needs.
add_library(koi_fitting_readers_fuzz STATIC ${KOI_ROOT}/fitting/src/readers.cpp ${KOI_ROOT}/fitting/src/parts.cpp
            ${KOI_ROOT}/fitting/src/hdf5_readers.cpp ${KOI_ROOT}/fitting/src/pickle.cpp)
target_include_directories(koi_fitting_readers_fuzz PUBLIC ${KOI_ROOT}/fitting/include ${KOI_ROOT}/fitting/src)
target_link_libraries(koi_fitting_readers_fuzz PUBLIC koi_kinematics_fuzz PkgConfig::HDF5)
# The study-spec reader and its point expansion: study/'s spec.cpp and the case checks it calls
# (swimmer/src/checks.cpp needs only kinematics/ and the solver's header, not its library).
add_library(koi_study_spec_fuzz STATIC ${KOI_ROOT}/study/src/spec.cpp ${KOI_ROOT}/swimmer/src/checks.cpp)
target_include_directories(koi_study_spec_fuzz PUBLIC ${KOI_ROOT}/study/include ${KOI_ROOT}/swimmer/include
                           ${KOI_ROOT}/solver/include)
target_link_libraries(koi_study_spec_fuzz PUBLIC koi_kinematics_fuzz)
foreach(t case midlines trackers pickle study)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE koi_fitting_readers_fuzz)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
target_link_libraries(fuzz_study PRIVATE koi_study_spec_fuzz)
target_compile_definitions(fuzz_study PRIVATE KOI_CASES_DIR="${KOI_ROOT}/data/cases")
