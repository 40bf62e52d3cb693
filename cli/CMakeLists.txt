# The single `biax` executable. Subcommands are cli/*_command.cpp files that register
# themselves (see command.h); the glob picks up a new one without editing this file.
file(GLOB BIAX_COMMAND_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cpp)
add_executable(biax main.cpp ${BIAX_COMMAND_SOURCES})
target_link_libraries(biax PRIVATE biax_common biax_imageio biax_tracking biax_dem biax_biaxial biax_calibrate biax_analysis biax_study CLI11::CLI11 OpenMP::OpenMP_CXX)
set_target_properties(biax PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(biax PRIVATE BIAX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # biax demo finds sample_frames/
