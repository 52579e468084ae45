add_executable(koi_solver_bench bench_solver.cpp)
target_link_libraries(koi_solver_bench PRIVATE koi_solver benchmark::benchmark)
# BM_PoissonSolve times the solver's internal Poisson solve directly.
target_include_directories(koi_solver_bench PRIVATE ${CMAKE_SOURCE_DIR}/solver/src)
