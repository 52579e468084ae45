# End-to-end: koi demo (simulate HT coarsely, render it, koi run on the video, report), then a
# rerun that must skip every finished stage, koi run's one-line errors, and koi run --ensemble on
# the same video (test_run_ensemble.sh).
add_test(NAME app.pipeline.demo_and_rerun
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_pipeline.sh $<TARGET_FILE:koi> ${CMAKE_CURRENT_BINARY_DIR}/pipeline_run)
set_tests_properties(app.pipeline.demo_and_rerun PROPERTIES TIMEOUT 900 FIXTURES_SETUP koi_pipeline_run)

# Issue 17 in headless Chromium (tests/report/check_uncertainty_report.sh, skipped without
# chromium): the report of the pipeline test's koi run --verify --ensemble 3 at 32 cells/L, and
# (label heavy) koi run --verify --ensemble 16 on koi demo's video at the default grid, whose
# folder is kept so that a killed run resumes (test_demo_uncertainty.sh).
add_test(NAME app.pipeline.uncertainty_report_chromium
         COMMAND bash ${CMAKE_SOURCE_DIR}/tests/report/check_uncertainty_report.sh ${CMAKE_CURRENT_BINARY_DIR}/pipeline_run/both
                 ${CMAKE_CURRENT_BINARY_DIR}/pipeline_run_chromium 3)
set_tests_properties(app.pipeline.uncertainty_report_chromium PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED koi_pipeline_run)
add_test(NAME app.demo_uncertainty_default_grid
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_demo_uncertainty.sh $<TARGET_FILE:koi>
                 ${CMAKE_SOURCE_DIR}/tests/report/check_uncertainty_report.sh ${CMAKE_CURRENT_BINARY_DIR}/demo_uncertainty 16)
set_tests_properties(app.demo_uncertainty_default_grid PROPERTIES LABELS heavy TIMEOUT 14400 SKIP_RETURN_CODE 77
                     ENVIRONMENT "OMP_WAIT_POLICY=passive")

add_test(NAME app.pipeline.real_trout
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_trout.sh $<TARGET_FILE:koi> ${KOI_SHARED_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/trout_run)
set_tests_properties(app.pipeline.real_trout PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)

# Closed loop (issue 7): koi demo --case ht / mt at 64 cells/L (simulate, film, koi run),
# then the predicted trajectory, turning angle and fitted A_max, λ, T against the first
# simulation (bars and how they are computed: test_closed_loop.cpp, docs/pipeline.md).
add_executable(koi_closed_loop_tests test_closed_loop.cpp)
target_link_libraries(koi_closed_loop_tests PRIVATE koi_report koi_kinematics GTest::gtest_main)
target_compile_definitions(koi_closed_loop_tests PRIVATE
  KOI_BIN="$<TARGET_FILE:koi>" KOI_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  KOI_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}" KOI_CLOSED_LOOP_CELLS=64)
add_dependencies(koi_closed_loop_tests koi)
# Passive OpenMP waits: on cores shared with other jobs libgomp's spinning barriers cost more
# than the work (docs/swimmer.md); the loop took 44 s of CPU on idle cores, 4 min 48 s at load 8.
gtest_discover_tests(koi_closed_loop_tests TEST_PREFIX "app." DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 600 ENVIRONMENT "OMP_WAIT_POLICY=passive")

# Issue 18's hostile-user probes of every command (outputs over inputs, names that leave their
# folder, NaN and absurd values, --check, up-front estimates, exceptions, truncated video, Ctrl-C).
add_test(NAME app.cli_safety
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_safety.sh $<TARGET_FILE:koi> ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_safety)
set_tests_properties(app.cli_safety PROPERTIES TIMEOUT 180 ENVIRONMENT "OMP_WAIT_POLICY=passive")

# koi run killed with SIGKILL at each stage and at random moments, then run again
# (test_run_crash.cpp): the folder must equal an uninterrupted run's, byte for byte.
add_executable(koi_run_crash_tests test_run_crash.cpp)
target_link_libraries(koi_run_crash_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(koi_run_crash_tests PRIVATE KOI_BIN="$<TARGET_FILE:koi>" KOI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(koi_run_crash_tests koi)
gtest_discover_tests(koi_run_crash_tests TEST_PREFIX "app." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# koi run FOLDER -o DIR: two rendered clips and a corrupt file at 16 cells/L, the per-video
# manifest, index.csv/index.html, the rerun that redoes nothing, an image folder still one run.
add_test(NAME app.run_folder
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_run_folder.sh $<TARGET_FILE:koi> ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/run_folder)
set_tests_properties(app.run_folder PROPERTIES TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=passive")
# The same batch through `koi run FOLDER --snakefile` and `snakemake --cores 2` (skips without snakemake).
add_test(NAME app.run_folder_snakemake
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_run_folder_snakemake.sh $<TARGET_FILE:koi> ${CMAKE_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/run_folder_snakemake)
set_tests_properties(app.run_folder_snakemake PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
