find_package(OpenSSL REQUIRED)
# The git commit of the sources, when they are a git checkout (stamps record it).
set(SCENELABEL_GIT_COMMIT "")
find_package(Git QUIET)
if(GIT_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=12 HEAD
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE SCENELABEL_GIT_COMMIT
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
configure_file(build_info.h.in ${CMAKE_BINARY_DIR}/generated/scenelabel/batch/build_info.h)
scenelabel_library(batch
  SOURCES batch.cc config.cc fingerprint.cc local_engine.cc run_task.cc slurm_engine.cc stamp.cc
          status.cc
  DEPS scenelabel_importers scenelabel_io
  PRIVATE_DEPS OpenSSL::Crypto)
target_include_directories(scenelabel_batch PRIVATE ${CMAKE_BINARY_DIR}/generated)
scenelabel_test(batch_test SOURCES batch_test.cc DEPS scenelabel_batch)
