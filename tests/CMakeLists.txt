# One GoogleTest executable per module: tests/<module>/*_test.cpp. Tests find shipped data
# (sample_frames/, examples/) through BIAX_SOURCE_DIR.
include(GoogleTest)
foreach(module common imageio tracking dem biaxial calibrate analysis study)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*_test.cpp)
  if(sources)
    add_executable(biax_${module}_tests ${sources})
    target_link_libraries(biax_${module}_tests PRIVATE biax_${module} GTest::gtest GTest::gtest_main OpenMP::OpenMP_CXX)
    # Tests compare against OpenCV's own codecs and write test videos, which biax itself never links.
    target_link_libraries(biax_${module}_tests PRIVATE ${OpenCV_LIBS})
    target_compile_definitions(biax_${module}_tests PRIVATE
      BIAX_SOURCE_DIR="${PROJECT_SOURCE_DIR}" BIAX_BINARY="$<TARGET_FILE:biax>")
    gtest_discover_tests(biax_${module}_tests DISCOVERY_TIMEOUT 120 WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
                         PROPERTIES LABELS ${module})
  endif()
endforeach()
