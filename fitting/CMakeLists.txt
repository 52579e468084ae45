find_package(Threads REQUIRED)
# DeepLabCut's and SLEAP's native files are HDF5 (Debian: libhdf5-dev).
# (pkg-config: FindHDF5 needs the C language enabled.)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)
add_library(koi_fitting
  src/readers.cpp
  src/hdf5_readers.cpp
  src/pickle.cpp
  src/parts.cpp
  src/geometry.cpp
  src/segmentation.cpp
  src/fit.cpp
  src/fit_solve.cpp
  src/schur_covariance.cpp
  src/spectrum.cpp
  src/output.cpp
  src/batch.cpp
  src/status.cpp
  src/bout_kinematics.cpp)
target_include_directories(koi_fitting PUBLIC include)
target_link_libraries(koi_fitting PUBLIC koi_kinematics PRIVATE Ceres::ceres Threads::Threads PkgConfig::HDF5)
