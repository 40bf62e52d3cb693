# ctest: install the build tree into an empty folder and use it from elsewhere, as a user would.
#   install.tree      cmake --install into build/install_test (emptied first); then, from another
#                     folder, <prefix>/bin/biax --version and biax track sample_frames/disks, and
#                     `import biax` from the installed Python package (its plugin beside it)
#   install.consumer  tests/consumer configured against that prefix, built and run
set(BIAX_TEST_PREFIX ${PROJECT_BINARY_DIR}/install_test)
add_test(NAME install.tree
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/consumer/install_test.sh ${PROJECT_BINARY_DIR} ${BIAX_TEST_PREFIX}
                 ${PROJECT_SOURCE_DIR} $<IF:$<BOOL:${BIAX_BUILD_PYTHON}>,${Python3_EXECUTABLE},none>)
set_tests_properties(install.tree PROPERTIES FIXTURES_SETUP biax_installed LABELS install)
add_test(NAME install.consumer
         COMMAND bash -c "set -e; rm -rf \"$1\"; ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR}/tests/consumer -B \"$1\" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${BIAX_TEST_PREFIX} >/dev/null; ${CMAKE_COMMAND} --build \"$1\"; \"$1\"/biax_consumer"
                 bash ${PROJECT_BINARY_DIR}/consumer_build)
set_tests_properties(install.consumer PROPERTIES FIXTURES_REQUIRED biax_installed LABELS install)
