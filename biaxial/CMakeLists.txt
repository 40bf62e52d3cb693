# biax_biaxial — the biaxial test protocol on the DEM engine: sample generation, isotropic
# compression, constant-sigma3 shear, history, snapshots, maps (OpenCV drawing), checkpoints.
file(GLOB BIAX_BIAXIAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(biax_biaxial ${BIAX_BIAXIAL_SOURCES})
target_include_directories(biax_biaxial PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(biax_biaxial SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_biaxial PUBLIC biax_common biax_dem PRIVATE biax_imageio opencv_core opencv_imgproc OpenMP::OpenMP_CXX)
