# Fuzzing the readers (issue 18): each libFuzzer target runs 30 s from its seed corpus in
# tests/fuzz/corpus/<target> (label fuzz; longer runs: docs/formats.md, "Fuzzing"). The targets
# need clang (-fsanitize=fuzzer), which run.sh installs, so tests/fuzz is a project of its own,
# built here as an ExternalProject. Test names carry the module whose reader they fuzz.
set(KOI_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR}/tests/fuzz)
set(KOI_FUZZ_BIN ${CMAKE_CURRENT_BINARY_DIR}/tests/fuzz)
find_program(KOI_FUZZ_CXX NAMES clang++-14 clang++)
if(KOI_FUZZ_CXX)
  include(ExternalProject)
  ExternalProject_Add(koi_fuzz
    SOURCE_DIR ${KOI_FUZZ_DIR}
    BINARY_DIR ${KOI_FUZZ_BIN}
    CMAKE_ARGS -DCMAKE_CXX_COMPILER=${KOI_FUZZ_CXX} -DCMAKE_BUILD_TYPE=RelWithDebInfo
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON)
  foreach(pair kinematics:case kinematics:midlines fitting:trackers fitting:pickle study:study)
    string(REPLACE ":" ";" parts ${pair})
    list(GET parts 0 module)
    list(GET parts 1 t)
    add_test(NAME ${module}.fuzz.${t}
             COMMAND bash ${KOI_FUZZ_DIR}/run_fuzz.sh ${KOI_FUZZ_BIN}/fuzz_${t} ${KOI_FUZZ_DIR}/corpus/${t}
                     ${KOI_FUZZ_BIN}/work_${t} 30)
    set_tests_properties(${module}.fuzz.${t} PROPERTIES LABELS fuzz TIMEOUT 120)
  endforeach()
else()
  add_test(NAME fuzz COMMAND sh -c "echo 'clang++ not found: the fuzz targets are not built (run.sh installs clang)'; exit 77")
  set_tests_properties(fuzz PROPERTIES LABELS fuzz SKIP_RETURN_CODE 77)
endif()
