# Installation: the biax executable (bin/), its OpenCV I/O plugin where the loader looks
# (lib/biax/, i.e. <exe>/../lib/biax; see imageio/src/plugin_loader.cpp), the libraries and their
# headers with a CMake package (lib/cmake/biax: biax::camera, biax::tracking, biax::synthetic,
# biax::dem, biax::biaxial, biax::calibrate), the Python package (python/CMakeLists.txt), and a .deb through CPack.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS biax RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
install(TARGETS biax_opencv_io LIBRARY DESTINATION lib/biax COMPONENT runtime)

set(BIAX_EXPORTED common imageio camera tracking synthetic dem biaxial calibrate)
foreach(m ${BIAX_EXPORTED})
  set_target_properties(biax_${m} PROPERTIES EXPORT_NAME ${m})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${m}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
endforeach()
list(TRANSFORM BIAX_EXPORTED PREPEND biax_ OUTPUT_VARIABLE BIAX_EXPORTED_TARGETS)
install(TARGETS ${BIAX_EXPORTED_TARGETS} EXPORT biaxTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(BIAX_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/biax)
install(EXPORT biaxTargets NAMESPACE biax:: DESTINATION ${BIAX_CMAKE_DIR} COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/biaxConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cmake/biaxConfig.cmake INSTALL_DESTINATION ${BIAX_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/biaxConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/biaxConfig.cmake ${PROJECT_BINARY_DIR}/cmake/biaxConfigVersion.cmake
        DESTINATION ${BIAX_CMAKE_DIR} COMPONENT dev)

# cpack -G DEB --config build/CPackConfig.cmake: one package with everything above, installed
# under /usr; its dependencies are the Debian runtime packages of the shared libraries it links
# (dpkg-shlibdeps) and of the Python package.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME biax)
set(CPACK_PACKAGE_VENDOR "biax")
set(CPACK_PACKAGE_CONTACT "biax maintainers <biax@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Biaxial shear tests on rod assemblies: particle tracking, 2D polygon DEM, calibration")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3, python3-numpy, python3-pandas")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "gnuplot-nox, python3-matplotlib")
set(CPACK_STRIP_FILES ON)
include(CPack)
