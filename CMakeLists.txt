cmake_minimum_required(VERSION 3.25)
project(biax VERSION 0.1.0 LANGUAGES CXX)

# biax: biaxial shear tests on rod assemblies — tracking, a 2D polygon DEM, calibration.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BIAX_BUILD_TESTS "Build the GoogleTest suite" ON)
option(BIAX_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(BIAX_BUILD_PYTHON "Build the Python module (import biax; pybind11, python3-dev)" ON)
option(BIAX_NATIVE "Compile for this machine's CPU (-march=native); results stay bit-reproducible only on the same CPU" OFF)
option(BIAX_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; see fuzz/README.md)" OFF)

option(BIAX_WERROR "Treat compiler warnings as errors (CI builds with it)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(BIAX_WERROR)
  add_compile_options(-Werror)
  # GCC 12 reports -Wrestrict inside std::string's operator+ on "literal" + std::string
  # (GCC bug 105329, a false positive wherever it gets inlined): a warning there, not an error.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-error=restrict)
  endif()
endif()
if(BIAX_BUILD_PYTHON)
  # The libraries are linked into the Python module (a shared object) as well as into biax.
  # -fno-semantic-interposition keeps the inlining of a non-PIC build. Measured (biax -j 1
  # simulate examples/biaxial_quick.toml, 3 runs each, loaded 2-core machine): 1.31-1.70e6
  # particle-steps/s without PIC, 1.42-1.74e6 with it; history.csv byte-identical.
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
  # Debian's interpreter (with python3-numpy, -pandas, -pytest), not the first python3 on PATH
  # (a pyenv one, say); -DPython3_EXECUTABLE=... chooses another.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
  endif()
endif()
if(BIAX_NATIVE)
  add_compile_options(-march=native)
endif()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(OpenMP REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# Where the executable looks for nothing at run time; outputs go where the user says.
set(BIAX_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

if(BIAX_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "BIAX_BUILD_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage instrumentation for every library the fuzz targets reach; fuzz/ links libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
add_subdirectory(common)
add_subdirectory(imageio)
add_subdirectory(camera)
add_subdirectory(tracking)
add_subdirectory(synthetic)
add_subdirectory(dem)
add_subdirectory(biaxial)
add_subdirectory(calibrate)
add_subdirectory(analysis)
add_subdirectory(study)
add_subdirectory(apps/demo)  # biax demo: an application over the libraries, linked by cli/ only
add_subdirectory(cli)
if(BIAX_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(BIAX_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(BIAX_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(BIAX_BUILD_PYTHON)
  add_subdirectory(python)  # after enable_testing(): it registers the pytest files with ctest
  if(BIAX_BUILD_TESTS)
    add_subdirectory(tests/docs)  # the documentation site, the notebooks and pip install . (labels docs, notebooks, pip)
  endif()
endif()
include(cmake/BiaxInstall.cmake)
if(BIAX_BUILD_TESTS)
  include(cmake/BiaxInstallTests.cmake)
endif()
