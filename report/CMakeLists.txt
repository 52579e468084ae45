add_library(koi_report
  src/canvas.cpp
  src/plot.cpp
  src/metrics.cpp
  src/run_folder.cpp
  src/figures.cpp
  src/ensemble_view.cpp
  src/html.cpp
  src/fit_notes.cpp
  src/uncertainty_view.cpp
  src/report.cpp
  src/index.cpp)
target_include_directories(koi_report PUBLIC include)
target_link_libraries(koi_report PUBLIC koi_kinematics opencv_core PRIVATE opencv_imgproc opencv_imgcodecs)
