# The parsers of user files under fuzzing (fuzz_parsers.h). The regression test runs in every
# build; the libFuzzer targets fuzz_<parser> only in a clang build with SCENELABEL_FUZZ=ON
# (scripts/fuzz.sh, `make fuzz`).
add_library(scenelabel_fuzz_parsers STATIC fuzz_parsers.cc)
target_include_directories(scenelabel_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_compile_options(scenelabel_fuzz_parsers PRIVATE ${SCENELABEL_WARNINGS})
target_link_libraries(scenelabel_fuzz_parsers PUBLIC scenelabel_io)

if(SCENELABEL_FUZZ)
  foreach(parser annotations metadata frames_csv odometry_csv tum trajectory_log intrinsics
                 camera_matrix npy label_csv sunrgbd_calib sunrgbd_label)
    add_executable(fuzz_${parser} fuzz_main.cc)
    target_compile_definitions(fuzz_${parser} PRIVATE SCENELABEL_FUZZ_PARSER="${parser}")
    target_link_libraries(fuzz_${parser} PRIVATE scenelabel_fuzz_parsers)
    target_link_options(fuzz_${parser} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_${parser} scenelabel_fuzz_parsers)
    list(APPEND SCENELABEL_FUZZ_TARGETS fuzz_${parser})
  endforeach()
  add_custom_target(fuzz_targets DEPENDS ${SCENELABEL_FUZZ_TARGETS})
endif()
