# Google Benchmark programs: bench/<name>_bench.cpp -> build/bench/<name>_bench.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE biax_camera biax_tracking biax_synthetic biax_dem biax_biaxial biax_calibrate ${OpenCV_LIBS} benchmark::benchmark OpenMP::OpenMP_CXX)
  target_compile_definitions(${name} PRIVATE BIAX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
