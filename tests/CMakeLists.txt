add_library(scenelabel_testing STATIC testing/testing.cc testing/meshes.cc)
target_include_directories(scenelabel_testing PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(scenelabel_testing PUBLIC GTest::gtest scenelabel_util scenelabel_geometry)
# Where the sources and the CLI binary are; the environment variables of the same names override.
target_compile_definitions(scenelabel_testing PRIVATE
  SCENELABEL_DEFAULT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SCENELABEL_DEFAULT_BIN="${CMAKE_BINARY_DIR}/bin/scenelabel"
  SCENELABEL_TEST_CACHE="${CMAKE_BINARY_DIR}/test-cache")

scenelabel_test(import_e2e_test SOURCES e2e/import_e2e_test.cc e2e/real_data_e2e_test.cc
  DEPS scenelabel_io)
scenelabel_test(integrate_e2e_test SOURCES e2e/integrate_e2e_test.cc
  DEPS scenelabel_recon opencv_imgcodecs)
scenelabel_test(real_recon_e2e_test SOURCES e2e/real_recon_e2e_test.cc DEPS scenelabel_recon)
scenelabel_test(label_e2e_test SOURCES e2e/label_e2e_test.cc DEPS scenelabel_io opencv_imgcodecs opencv_imgproc)
scenelabel_test(studio_e2e_test SOURCES e2e/studio_e2e_test.cc DEPS scenelabel_io opencv_imgcodecs)
scenelabel_test(fit_e2e_test SOURCES e2e/fit_e2e_test.cc DEPS scenelabel_studio)

add_subdirectory(fuzz)
scenelabel_test(fuzz_regression_test SOURCES fuzz/fuzz_regression_test.cc DEPS scenelabel_fuzz_parsers)
scenelabel_test(kill_e2e_test SOURCES e2e/kill_e2e_test.cc DEPS scenelabel_studio)
scenelabel_test(batch_e2e_test SOURCES e2e/batch_e2e_test.cc DEPS scenelabel_batch)
scenelabel_test(slurm_e2e_test SOURCES e2e/slurm_e2e_test.cc DEPS scenelabel_batch)
