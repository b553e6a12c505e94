# The Python module `holo` (docs/python.md): pybind11 and NumPy from Debian (pybind11-dev,
# python3-dev, python3-numpy), against Debian's own python3. The package is assembled in
# build/<preset>/python/holo, so that PYTHONPATH=build/release/python makes `import holo` work;
# its pytest suite runs under ctest. Not built under HOLO_SANITIZE: an extension module built
# with ASan cannot load into an uninstrumented python3 without LD_PRELOADing libasan.
option(HOLO_PYTHON "Build the Python module (pybind11, python3-dev, python3-numpy)" ON)
if(HOLO_SANITIZE OR NOT TARGET holo_pic)
  set(HOLO_PYTHON OFF)
endif()
if(NOT HOLO_PYTHON)
  message(STATUS "holo: Python module off")
  return()
endif()

# Debian's interpreter first: a python3 of a version manager earlier in PATH has none of
# Debian's python3-* packages.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
find_package(pybind11 2.10 CONFIG REQUIRED)
message(STATUS "holo: Python module for ${Python3_EXECUTABLE} ${Python3_VERSION}, NumPy ${Python3_NumPy_VERSION}, pybind11 ${pybind11_VERSION}")

set(HOLO_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
pybind11_add_module(holo_python MODULE NO_EXTRAS ${CMAKE_CURRENT_SOURCE_DIR}/python/holo_module.cpp)
set_target_properties(holo_python PROPERTIES OUTPUT_NAME _holo
                                             LIBRARY_OUTPUT_DIRECTORY ${HOLO_PYTHON_DIR}/holo)
target_link_libraries(holo_python PRIVATE holo_pic Python3::NumPy)
target_link_options(holo_python PRIVATE -Wl,--as-needed)

# The pure-Python part of the package, copied beside the extension on every build.
file(GLOB HOLO_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/holo/*)
set(HOLO_PYTHON_COPIES)
foreach(file ${HOLO_PYTHON_FILES})
  get_filename_component(name ${file} NAME)
  add_custom_command(OUTPUT ${HOLO_PYTHON_DIR}/holo/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${file} ${HOLO_PYTHON_DIR}/holo/${name}
    DEPENDS ${file} VERBATIM)
  list(APPEND HOLO_PYTHON_COPIES ${HOLO_PYTHON_DIR}/holo/${name})
endforeach()
add_custom_target(holo_python_files ALL DEPENDS ${HOLO_PYTHON_COPIES})
add_dependencies(holo_python holo_python_files)

if(HOLO_BUILD_TESTS)
  # python/tests (API, round trips against the CLI, errors, leaks, threads) and the examples.
  add_test(NAME python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/tests)
  set_tests_properties(python.pytest PROPERTIES
    ENVIRONMENT "PYTHONPATH=${HOLO_PYTHON_DIR};HOLO_BINARY=$<TARGET_FILE:holo>;HOLO_CACHE_DIR=${CMAKE_BINARY_DIR}/test-cache;MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1"
    TIMEOUT 300)
endif()

install(TARGETS holo_python LIBRARY DESTINATION ${HOLO_INSTALL_PYTHONDIR}/holo)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python/holo/ DESTINATION ${HOLO_INSTALL_PYTHONDIR}/holo)
