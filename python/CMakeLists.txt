# `import biax`: the pybind11 module biax._core (src/) under the pure-Python package biax/
# (keyword arguments -> TOML keys, columns -> DataFrames). In the build tree the package is
# build/python/biax/, importable with PYTHONPATH=build/python; installed into Python's
# platform-specific site folder under the prefix (with the OpenCV I/O plugin beside it).
find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG REQUIRED)

pybind11_add_module(biax_python MODULE src/module.cpp src/run_bindings.cpp)
target_link_libraries(biax_python PRIVATE biax_common biax_imageio biax_camera biax_tracking biax_synthetic biax_dem biax_biaxial OpenMP::OpenMP_CXX)
target_include_directories(biax_python SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
set_target_properties(biax_python PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/biax)

# The pure-Python part, copied beside the module at build time (edits are picked up by a build).
set(BIAX_PY_SOURCES biax/__init__.py biax/__main__.py biax/_cli.py)
set(BIAX_PY_OUTPUTS)
foreach(f ${BIAX_PY_SOURCES})
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/python/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${PROJECT_BINARY_DIR}/python/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f} VERBATIM)
  list(APPEND BIAX_PY_OUTPUTS ${PROJECT_BINARY_DIR}/python/${f})
endforeach()
add_custom_target(biax_python_package ALL DEPENDS ${BIAX_PY_OUTPUTS})
add_dependencies(biax_python biax_python_package)

# Where the package goes under the install prefix: Debian's python3 looks in
# lib/python3/dist-packages (/usr/lib/python3/dist-packages, /usr/local/lib/python3/dist-packages).
set(BIAX_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING "Install folder of the biax Python package, relative to the prefix")
install(TARGETS biax_python LIBRARY DESTINATION ${BIAX_PYTHON_INSTALL_DIR}/biax COMPONENT python)
install(FILES ${BIAX_PY_SOURCES} DESTINATION ${BIAX_PYTHON_INSTALL_DIR}/biax COMPONENT python)
install(TARGETS biax_opencv_io LIBRARY DESTINATION ${BIAX_PYTHON_INSTALL_DIR}/biax COMPONENT python)

if(BIAX_BUILD_TESTS)
  # One ctest per test file, with Debian's interpreter (the one the module was built for).
  file(GLOB BIAX_PY_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
  foreach(t ${BIAX_PY_TESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python.${name} COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(python.${name} PROPERTIES LABELS python
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;BIAX_BINARY=$<TARGET_FILE:biax>;BIAX_SOURCE_DIR=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
  if(EXISTS ${PROJECT_SOURCE_DIR}/examples/quickstart.py)
  add_test(NAME python.quickstart COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/quickstart.py
           --out ${PROJECT_BINARY_DIR}/python_quickstart WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(python.quickstart PROPERTIES LABELS python
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
  endif()
endif()
