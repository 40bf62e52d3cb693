# biax_camera: a camera's geometry and its calibration — the lens model (OpenCV's pinhole and
# distortion), the pose of a plane before it and plane homographies, the camera model a synthetic
# view is drawn through, the checkerboard, and `biax camera calibrate`'s lens and sample-plane fits
# (the one user of OpenCV's calib3d). Public headers: include/biax/camera/.
add_library(biax_camera
  src/lens.cpp
  src/camera_model.cpp
  src/checkerboard.cpp
  src/calibration.cpp
)
target_include_directories(biax_camera PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(biax_camera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_camera PUBLIC biax_common opencv_core PRIVATE opencv_imgproc opencv_calib3d)
