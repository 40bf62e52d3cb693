# The documentation, the notebooks and `pip install .`: ctest labels docs, notebooks,
# pip. Added from the top-level CMakeLists.txt after python/ (they need the module and
# Python3_EXECUTABLE). None of them carries a module label, so the sanitizer stage (.ci/sanitizers) never selects them.
#   notebook.<name>        jupyter nbconvert --execute of examples/notebooks/<name>.ipynb, its
#                          figures and numbers checked (tests/docs/run_notebook.py); the executed
#                          notebooks go to build/docs/notebooks/, which the site includes
#   docs.build             docs/build_docs.py: Doxygen, then sphinx-build -W into build/docs/html
#   docs.links             every internal link, anchor and resource of the site resolves offline
#   docs.config_reference  every key of every --print-config is in the configuration reference
#   docs.chromium          headless Chromium renders the figures of the landing page, of a
#                          tutorial and of a notebook (screenshots in build/docs/screenshots/)
#   docs.doctest           the Examples of the Python docstrings run (doctest)
#   docs.readme            README.md is a landing page that stays true (tests/docs/check_readme.py)
#   pip.install            pip install . in a fresh venv, biax --version and biax.track from
#                          elsewhere, pip uninstall leaves nothing (tests/pip/pip_install_test.sh)
set(BIAX_DOCS_OUT ${PROJECT_BINARY_DIR}/docs)
set(BIAX_DOCS_ENV "PYTHONPATH=${PROJECT_BINARY_DIR}/python;BIAX_BINARY=$<TARGET_FILE:biax>;BIAX_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")

file(GLOB BIAX_NOTEBOOKS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/notebooks/*.ipynb)
set(BIAX_NOTEBOOK_TESTS)
foreach(nb ${BIAX_NOTEBOOKS})
  get_filename_component(name ${nb} NAME_WE)
  add_test(NAME notebook.${name}
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_notebook.py ${nb} --out ${BIAX_DOCS_OUT}/notebooks)
  set_tests_properties(notebook.${name} PROPERTIES LABELS "docs;notebooks" TIMEOUT 300
                       FIXTURES_SETUP biax_notebooks ENVIRONMENT "${BIAX_DOCS_ENV}")
  list(APPEND BIAX_NOTEBOOK_TESTS ${nb})
endforeach()

add_test(NAME docs.build COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/docs/build_docs.py --build ${PROJECT_BINARY_DIR}
                                 --out ${BIAX_DOCS_OUT})
set_tests_properties(docs.build PROPERTIES LABELS docs TIMEOUT 900 FIXTURES_REQUIRED biax_notebooks
                     FIXTURES_SETUP biax_docs_site ENVIRONMENT "${BIAX_DOCS_ENV}")
add_test(NAME docs.links COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_site.py links ${BIAX_DOCS_OUT}/html)
add_test(NAME docs.config_reference
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_site.py config ${BIAX_DOCS_OUT}/html $<TARGET_FILE:biax>)
add_test(NAME docs.chromium
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_site.py chromium ${BIAX_DOCS_OUT}/html
                 index.html guide/track.html notebooks/quick_simulation.html --screenshots ${BIAX_DOCS_OUT}/screenshots)
set_tests_properties(docs.links docs.config_reference docs.chromium PROPERTIES LABELS docs TIMEOUT 300
                     FIXTURES_REQUIRED biax_docs_site)

add_test(NAME docs.doctest COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/doctest.sh ${PROJECT_SOURCE_DIR} ${Python3_EXECUTABLE})
add_test(NAME docs.readme COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_readme.py ${PROJECT_SOURCE_DIR} $<TARGET_FILE:biax>)
set_tests_properties(docs.doctest docs.readme PROPERTIES LABELS docs TIMEOUT 300 ENVIRONMENT "${BIAX_DOCS_ENV}")

add_test(NAME pip.install COMMAND bash ${PROJECT_SOURCE_DIR}/tests/pip/pip_install_test.sh ${PROJECT_SOURCE_DIR}
                                  ${PROJECT_BINARY_DIR} ${Python3_EXECUTABLE})
set_tests_properties(pip.install PROPERTIES LABELS pip TIMEOUT 900)

# cmake --build build --target docs: the notebooks executed, then the site (build/docs/html).
set(BIAX_DOCS_COMMANDS)
foreach(nb ${BIAX_NOTEBOOKS})
  list(APPEND BIAX_DOCS_COMMANDS COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python
       BIAX_BINARY=$<TARGET_FILE:biax> BIAX_SOURCE_DIR=${PROJECT_SOURCE_DIR}
       ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_notebook.py ${nb} --out ${BIAX_DOCS_OUT}/notebooks)
endforeach()
add_custom_target(docs ${BIAX_DOCS_COMMANDS}
                  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/docs/build_docs.py --build ${PROJECT_BINARY_DIR} --out ${BIAX_DOCS_OUT}
                  DEPENDS biax biax_python USES_TERMINAL VERBATIM
                  COMMENT "Executing the notebooks and building the documentation into ${BIAX_DOCS_OUT}/html")
