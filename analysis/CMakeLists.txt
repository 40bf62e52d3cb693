# biax_analysis — kinematics of particle assemblies from any source (DEM states, tracked
# trajectories): local strains from a Delaunay triangulation of the centres, shear-band membership,
# strain maps; Wadell roundness (and a particle image binarised for it); curve fits (the
# errors-in-both-variables one with Ceres, src/odr.cpp).
# CGAL's headers stay in src/delaunay.cpp (they are slow to compile).
find_package(CGAL REQUIRED)
add_library(biax_analysis
  src/delaunay.cpp
  src/fits.cpp
  src/local_strain.cpp
  src/odr.cpp
  src/particle_image.cpp
  src/roundness.cpp
  src/state_pairs.cpp
  src/strain_map.cpp
)
target_include_directories(biax_analysis PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_include_directories(biax_analysis SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_analysis PUBLIC biax_common PRIVATE biax_imageio CGAL::CGAL opencv_core opencv_imgproc Eigen3::Eigen Ceres::ceres OpenMP::OpenMP_CXX)
