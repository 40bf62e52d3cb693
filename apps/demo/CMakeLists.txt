# biax_demo: the application behind `biax demo` (include/biax/demo/demo.h). It drives the
# libraries end to end (DEM experiments, render, track, calibrate, validate), so it links them
# all; only the cli links it, and it is not installed or exported.
add_library(biax_demo src/demo.cpp)
target_include_directories(biax_demo PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(biax_demo PUBLIC biax_common PRIVATE biax_camera biax_tracking biax_synthetic biax_biaxial biax_calibrate)
