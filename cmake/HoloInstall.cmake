# The installed tree (cmake --install build/release --prefix P): the shared library libholo
# with the public header, the `holo` executable, the Python module, the docs, an exported CMake
# package (find_package(holo) gives holo::holo) and a pkg-config file (holo.pc); `cpack -G DEB`
# packs the same tree. docs/python.md "Installing".
# Not under HOLO_SANITIZE: a host outside the project would need ASan's run-time too, and CI's
# ASan build stays as it was.
if(HOLO_SANITIZE)
  message(STATUS "holo: shared library and install tree off under HOLO_SANITIZE")
  return()
endif()
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# holo_pic: what the two shared objects, libholo.so and the Python module, link: holo_core
# itself, which is compiled position-independent (without semantic interposition, so that GCC
# inlines across its functions as it does without -fPIC; CMakeLists.txt). The static archive
# gives each shared object only the members it calls (not the executable's cli, eval, batch and
# view), and --as-needed drops the shared libraries those members do not use. One compile of
# the library instead of two.
add_library(holo_pic ALIAS holo_core)

# libholo.so: the public API (include/holo/holo.h) over holo_pic, which links in statically and
# stays hidden (only holo::Renderer and holo::Error are the library's interface).
add_library(holo_shared SHARED ${CMAKE_CURRENT_SOURCE_DIR}/src/holo/api/holo_api.cpp)
target_link_libraries(holo_shared PRIVATE holo_pic)
target_link_options(holo_shared PRIVATE -Wl,--exclude-libs,ALL -Wl,--as-needed)
target_include_directories(holo_shared INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                                 $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(holo_shared INTERFACE cxx_std_17)
set_target_properties(holo_shared PROPERTIES OUTPUT_NAME holo EXPORT_NAME holo
                                             VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
add_library(holo::holo ALIAS holo_shared)

set(HOLO_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/holo)
# Debian's place for modules of its python3 (python3 -c "import sys; print(sys.path)").
set(HOLO_INSTALL_PYTHONDIR lib/python3/dist-packages CACHE STRING "Where cmake --install puts the Python package holo")

install(TARGETS holo_shared EXPORT holoTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} NAMELINK_COMPONENT Development
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/include/holo/holo.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/holo)
install(TARGETS holo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT holoTargets NAMESPACE holo:: DESTINATION ${HOLO_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/cmake/templates/holoConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/holoConfig.cmake INSTALL_DESTINATION ${HOLO_INSTALL_CMAKEDIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/holoConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/holoConfig.cmake ${CMAKE_BINARY_DIR}/holoConfigVersion.cmake
        DESTINATION ${HOLO_INSTALL_CMAKEDIR})
# The prefix relative to the .pc file, so that the tree works under any --prefix.
file(RELATIVE_PATH HOLO_PC_TO_PREFIX /root/${CMAKE_INSTALL_LIBDIR}/pkgconfig /root)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/cmake/templates/holo.pc.in ${CMAKE_BINARY_DIR}/holo.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/holo.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

if(HOLO_BUILD_TESTS)
  # Installs into a temporary prefix, then configures, builds and runs examples/render_frame.cpp
  # as an outside project through find_package(holo) and through pkg-config.
  add_test(NAME install.outside_project
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_install.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(install.outside_project PROPERTIES
    ENVIRONMENT "HOLO_CACHE_DIR=${CMAKE_BINARY_DIR}/test-cache" TIMEOUT 300)
endif()

# cpack -G DEB (run in the build folder): a Debian package of the installed tree. Its
# dependencies are the run-time packages of the libraries that scripts/install-deps.sh installs,
# as dpkg-shlibdeps reads them off the binaries, and Debian's python3 and python3-numpy for the
# module.
set(CPACK_PACKAGE_NAME holo)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "holo maintainers <holo@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "phase-only holograms for spatial light modulators, rendered from 3D scenes")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3, python3-numpy")
include(CPack)
