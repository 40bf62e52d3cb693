# One GoogleTest executable per module: tests/<module>/*_test.cpp, labelled with the module's name.
# Tests find shipped data (sample_frames/, examples/) through BIAX_SOURCE_DIR. A module's tests
# may draw on other libraries (BIAX_TEST_LIBS_<module>): the camera's and the tracker's are checked
# on frames and checkerboards of the synthetic camera, whose truth is in the tracker's terms.
include(GoogleTest)
set(BIAX_TEST_LIBS_camera biax_synthetic biax_tracking)
set(BIAX_TEST_LIBS_tracking biax_synthetic)
set(BIAX_TEST_LIBS_synthetic biax_tracking)
foreach(module common imageio camera tracking synthetic dem biaxial calibrate analysis study)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(sources)
    add_executable(biax_${module}_tests ${sources})
    target_link_libraries(biax_${module}_tests PRIVATE biax_${module} ${BIAX_TEST_LIBS_${module}} GTest::gtest GTest::gtest_main OpenMP::OpenMP_CXX)
    # Tests compare against OpenCV's own codecs and write test videos, which biax itself never links.
    target_link_libraries(biax_${module}_tests PRIVATE ${OpenCV_LIBS})
    # A module's tests may reach its internal headers (src/*.h), as the fuzz targets do; the
    # installed headers (include/) are only what users call.
    target_include_directories(biax_${module}_tests PRIVATE ${PROJECT_SOURCE_DIR}/${module}/src)
    target_compile_definitions(biax_${module}_tests PRIVATE
      BIAX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" BIAX_BINARY="$<TARGET_FILE:biax>")
    gtest_discover_tests(biax_${module}_tests DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
                         PROPERTIES LABELS ${module})
  endif()
endforeach()
