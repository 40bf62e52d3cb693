# biax_study — the roundness study end to end: a grid of biaxial runs (shapes x pressures x
# boundaries x seeds) executed through an Executor (local child processes; a cluster back end
# implements the same interface), reused and resumed by configuration hash, and collected into
# tables, fits, figures and one HTML report.
file(GLOB BIAX_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(biax_study ${BIAX_STUDY_SOURCES})
target_include_directories(biax_study PUBLIC include PRIVATE src)
target_include_directories(biax_study SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(biax_study PUBLIC biax_common biax_analysis PRIVATE biax_biaxial biax_imageio opencv_core opencv_imgproc PkgConfig::TOMLPP)
