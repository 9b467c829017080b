add_library(scenelabel_testing STATIC testing/testing.cc)
target_include_directories(scenelabel_testing PUBLIC ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(scenelabel_testing PUBLIC GTest::gtest scenelabel_util)
