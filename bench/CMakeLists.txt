# Benchmark helpers (not installed, not part of the toolkit).
add_executable(stray_baseline stray_baseline.cc)
target_link_libraries(stray_baseline PRIVATE scenelabel_io Open3D::Open3D opencv_imgcodecs opencv_imgproc)
add_executable(studio_fit studio_fit.cc)
target_link_libraries(studio_fit PRIVATE scenelabel_studio)
add_executable(proposals proposals.cc)
target_link_libraries(proposals PRIVATE scenelabel_studio)
add_executable(studio_eyes studio_eyes.cc)
target_link_libraries(studio_eyes PRIVATE scenelabel_studio scenelabel_labels)
