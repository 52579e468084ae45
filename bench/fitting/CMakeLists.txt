add_executable(bench_fitting bench_fitting.cpp)
target_link_libraries(bench_fitting PRIVATE koi_fitting benchmark::benchmark)
target_include_directories(bench_fitting PRIVATE ${CMAKE_SOURCE_DIR}/tests/fitting)
target_compile_definitions(bench_fitting PRIVATE KOI_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                               KOI_SHARED_DATA_DIR="${KOI_SHARED_DATA_DIR}")
