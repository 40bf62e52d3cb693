# biax_dem — see include/biax/dem/ for the public headers.
find_package(ZLIB REQUIRED)  # VTK snapshots: zlib-compressed binary arrays (src/vtk.cpp)
add_library(biax_dem
  src/broad_phase.cpp
  src/checkpoint.cpp
  src/contact_law.cpp
  src/forces.cpp
  src/integrator.cpp
  src/material.cpp
  src/measure.cpp
  src/narrow_phase.cpp
  src/shape.cpp
  src/state_file.cpp
  src/threads.cpp
  src/timestep.cpp
  src/vtk.cpp
  src/walls.cpp
  src/world.cpp
)
target_include_directories(biax_dem PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(biax_dem PUBLIC biax_common Eigen3::Eigen OpenMP::OpenMP_CXX PRIVATE PkgConfig::TOMLPP ZLIB::ZLIB)
