# koi_solver: the 2D incompressible flow solver with immersed bodies (docs/solver.md).
find_library(KOI_FFTW3_OMP_LIB fftw3_omp REQUIRED)
add_library(koi_solver
  src/poisson.cpp
  src/mac_grid.cpp
  src/composite_grid.cpp
  src/composite_poisson.cpp
  src/refined_simulation.cpp
  src/simulation.cpp
  src/penalization.cpp
  src/sampling.cpp
  src/bodies.cpp
  src/output.cpp
  src/validation.cpp
  src/validation_references.cpp)
target_include_directories(koi_solver PUBLIC include)
target_link_libraries(koi_solver
  PUBLIC Eigen3::Eigen
  PRIVATE ${KOI_FFTW3_OMP_LIB} PkgConfig::FFTW3 OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json
          opencv_core opencv_imgcodecs)
# OpenMP pragmas sit in the sources only; public headers do not need the flag.
