# The single `biax` executable. Subcommands are cli/*_command.cpp files that register
# themselves (see command.h); a new one is added to this list.
add_executable(biax
  main.cpp
  bands_command.cpp
  calibrate_command.cpp
  camera_command.cpp
  demo_command.cpp
  detect_command.cpp
  evaluate_command.cpp
  link_command.cpp
  render_command.cpp
  roundness_command.cpp
  simulate_command.cpp
  study_command.cpp
  track_command.cpp
)
target_link_libraries(biax PRIVATE biax_common biax_imageio biax_camera biax_tracking biax_synthetic biax_dem biax_biaxial biax_calibrate biax_demo biax_analysis biax_study CLI11::CLI11 OpenMP::OpenMP_CXX)
set_target_properties(biax PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(biax PRIVATE BIAX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # biax demo finds sample_frames/

# `biax --version` names the commit it was built from: generated/biax_git_commit.h, refreshed at
# every build (rewritten only when the commit or its dirty state changes).
add_custom_target(biax_git_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/generated/biax_git_commit.h
          -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/biax_git_commit.h
  COMMENT "biax: git commit for --version" VERBATIM)
add_dependencies(biax biax_git_commit)
target_include_directories(biax PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
