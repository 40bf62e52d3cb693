# biax_synthetic: synthetic data with exact truth, for the tests, the demo and the benches — the
# synthetic camera (render.h: frames of particle states; checkerboard_render.h; ground_truth.h),
# the supersampled camera (independent optics), the built-in kinematic scenario and its load log,
# and the score of a tracking against the truth (evaluate.h). Public headers: include/biax/synthetic/.
# The truth is written in the tracker's own terms (tracking/features.h).
add_library(biax_synthetic
  src/render.cpp
  src/ground_truth.cpp
  src/render_sequence.cpp
  src/checkerboard_render.cpp
  src/render_config.cpp
  src/supersampled_camera.cpp
  src/scenario.cpp
  src/loads.cpp
  src/evaluate.cpp
)
target_include_directories(biax_synthetic PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(biax_synthetic SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_synthetic PUBLIC biax_common biax_camera biax_tracking opencv_core
                      PRIVATE biax_imageio opencv_imgproc OpenMP::OpenMP_CXX)
