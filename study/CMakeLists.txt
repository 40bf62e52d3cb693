# biax_study — the roundness study end to end: a grid of biaxial runs (shapes x pressures x
# boundaries x seeds) executed through an Executor (local child processes; a cluster back end
# implements the same interface), reused and resumed by configuration hash, and collected into
# tables, fits, figures and one HTML report.
add_library(biax_study
  src/band_map.cpp
  src/collect.cpp
  src/local_executor.cpp
  src/run_table.cpp
  src/slurm_executor.cpp
  src/slurm_tools.cpp
  src/study.cpp
  src/study_config.cpp
  src/study_report.cpp
  src/study_status.cpp
)
target_include_directories(biax_study PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(biax_study SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_study PUBLIC biax_common biax_analysis PRIVATE biax_biaxial biax_imageio opencv_core opencv_imgproc PkgConfig::TOMLPP)
