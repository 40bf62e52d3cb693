# biax_common: the small pieces every module shares — user-facing errors, atomic output files,
# CSV tables, TOML-backed option schemas, gnuplot figures, terminal progress, run metadata.
add_library(biax_common
  src/error.cpp
  src/atomic_file.cpp
  src/csv.cpp
  src/choice.cpp
  src/config.cpp
  src/figure.cpp
  src/html_report.cpp
  src/progress.cpp
  src/run_info.cpp
  src/particle_state.cpp
  src/output_folder.cpp
)
target_include_directories(biax_common PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(biax_common PUBLIC nlohmann_json::nlohmann_json spdlog::spdlog PRIVATE PkgConfig::TOMLPP)
target_compile_definitions(biax_common PRIVATE BIAX_VERSION="${PROJECT_VERSION}")
