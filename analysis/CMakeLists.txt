# biax_analysis — kinematics of particle assemblies from any source (DEM states, tracked
# trajectories): local strains from a Delaunay triangulation of the centres, shear-band membership,
# strain maps; Wadell roundness; curve fits (the errors-in-both-variables one with Ceres, src/odr.cpp).
# CGAL's headers stay in src/delaunay.cpp (they are slow to compile).
find_package(CGAL REQUIRED)
file(GLOB BIAX_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(biax_analysis ${BIAX_ANALYSIS_SOURCES})
target_include_directories(biax_analysis PUBLIC include)
target_include_directories(biax_analysis SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_analysis PUBLIC biax_common PRIVATE biax_imageio CGAL::CGAL opencv_core opencv_imgproc Eigen3::Eigen Ceres::ceres OpenMP::OpenMP_CXX)
