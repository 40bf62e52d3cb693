# biax_tracking: from frames to trajectories and rotations — sticker detection and refinement,
# dots, linking, kinematics, the frame pipeline. Public headers: include/biax/tracking/.
add_library(biax_tracking
  src/circle_fit.cpp
  src/classify.cpp
  src/detect.cpp
  src/detect_config.cpp
  src/dots.cpp
  src/edge_profile.cpp
  src/feature_io.cpp
  src/frame_pipeline.cpp
  src/frames.cpp
  src/kinematics.cpp
  src/link.cpp
  src/link_subnet.cpp
  src/locate.cpp
  src/overlay.cpp
  src/refine.cpp
  src/refine_moments.cpp
  src/response_curve.cpp
  src/rotation.cpp
  src/track.cpp
  src/track_frames.cpp
)
target_include_directories(biax_tracking PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(biax_tracking SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_tracking PUBLIC biax_common biax_imageio opencv_core opencv_imgproc OpenMP::OpenMP_CXX
                      PRIVATE biax_camera PkgConfig::TOMLPP)
