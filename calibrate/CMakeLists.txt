# biax_calibrate — see include/biax/calibrate/ for the public headers.
add_library(biax_calibrate
  src/calibration.cpp
  src/calibration_design.cpp
  src/calibration_runs.cpp
  src/calibration_uncertainty.cpp
  src/curves.cpp
  src/dem_model.cpp
  src/experiment.cpp
  src/residuals.cpp
  src/run_store.cpp
  src/setup.cpp
  src/surrogate.cpp
  src/surrogate_solve.cpp
  src/validation.cpp
  src/workflow.cpp
)
target_include_directories(biax_calibrate PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(biax_calibrate PUBLIC biax_common biax_dem biax_biaxial Ceres::ceres PRIVATE PkgConfig::TOMLPP)
