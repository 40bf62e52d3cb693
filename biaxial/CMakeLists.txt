# biax_biaxial — the biaxial test protocol on the DEM engine: sample generation, isotropic
# compression, constant-sigma3 shear, history, snapshots, maps (OpenCV drawing), checkpoints.
add_library(biax_biaxial
  src/checkpointer.cpp
  src/config.cpp
  src/history.cpp
  src/maps.cpp
  src/protocol.cpp
  src/protocol_state.cpp
  src/sample.cpp
  src/servo_control.cpp
  src/simulate.cpp
)
target_include_directories(biax_biaxial PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(biax_biaxial SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_biaxial PUBLIC biax_common biax_dem PRIVATE biax_imageio opencv_core opencv_imgproc OpenMP::OpenMP_CXX)
