# libFuzzer targets (BIAX_BUILD_FUZZ=ON, clang): each feeds bytes to one of biax's readers and
# treats a biax::Error as the normal refusal (fuzz_util.h). The libraries are compiled with
# -fsanitize=fuzzer-no-link (top-level CMakeLists.txt); sanitizers come from CMAKE_CXX_FLAGS, e.g.
# -fsanitize=address,undefined as .ci/sanitizers configures them. Seeds: corpus/<target>/.
# Run one: build-san/fuzz/biax_fuzz_csv -max_total_time=60 fuzz/corpus/csv   (see fuzz/README.md)
set(BIAX_FUZZ_TARGETS csv config state checkpoint protocol image)
set(BIAX_FUZZ_LIBS_csv biax_common biax_tracking biax_synthetic)
set(BIAX_FUZZ_LIBS_config biax_common biax_biaxial)
set(BIAX_FUZZ_LIBS_state biax_common biax_tracking biax_synthetic biax_biaxial)
set(BIAX_FUZZ_LIBS_checkpoint biax_dem)
set(BIAX_FUZZ_LIBS_protocol biax_biaxial biax_dem)
set(BIAX_FUZZ_LIBS_image biax_imageio)
foreach(target ${BIAX_FUZZ_TARGETS})
  add_executable(biax_fuzz_${target} ${target}_fuzz.cpp)
  target_compile_options(biax_fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(biax_fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(biax_fuzz_${target} PRIVATE ${BIAX_FUZZ_LIBS_${target}})
  target_include_directories(biax_fuzz_${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()
# protocol.json's reader is internal to biax_biaxial (biaxial/src/checkpointer.h).
target_include_directories(biax_fuzz_protocol PRIVATE ${PROJECT_SOURCE_DIR}/biaxial/src)
# Each target as a ctest test (label fuzz) that fuzzes it for BIAX_FUZZ_SECONDS from its seeds.
foreach(target ${BIAX_FUZZ_TARGETS})
  add_test(NAME fuzz.${target} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_target.sh $<TARGET_FILE:biax_fuzz_${target}> ${target}
           ${CMAKE_CURRENT_BINARY_DIR}/fuzz-run/${target})
  set_tests_properties(fuzz.${target} PROPERTIES LABELS fuzz)
endforeach()
add_custom_target(biax_fuzz)
foreach(target ${BIAX_FUZZ_TARGETS})
  add_dependencies(biax_fuzz biax_fuzz_${target})
endforeach()
# The checkpoint target's seed writer (not a fuzz target; see make_seeds.cpp).
add_executable(biax_fuzz_make_seeds make_seeds.cpp)
target_link_libraries(biax_fuzz_make_seeds PRIVATE biax_dem)
target_link_libraries(biax_fuzz_make_seeds PRIVATE biax_imageio opencv_imgproc)
target_compile_definitions(biax_fuzz_make_seeds PRIVATE BIAX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
