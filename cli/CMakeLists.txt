# The single `biax` executable. Subcommands are cli/*_command.cpp files that register
# themselves (see command.h); the glob picks up a new one without editing this file.
file(GLOB BIAX_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cpp)
add_executable(biax main.cpp ${BIAX_COMMAND_SOURCES})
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
