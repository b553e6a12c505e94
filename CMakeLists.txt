cmake_minimum_required(VERSION 3.25)
project(holo VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(HOLO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HOLO_BUILD_TESTS "Build the test binary" ON)
option(HOLO_BUILD_BENCH "Build the Google Benchmark binary" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(HoloDependencies)
# The libFuzzer targets alone, in a build folder of their own (scripts/fuzz.sh, docs/robustness.md).
option(HOLO_FUZZ "Build only the libFuzzer targets of holo's parsers (clang; fuzz/fuzz.cmake)" OFF)
if(HOLO_FUZZ)
  include(fuzz/fuzz.cmake)
  return()
endif()
# holo view and holo slm; without them the commands say so (exit 2) and the rest builds.
option(HOLO_BUILD_VIEWER "Build the viewer window and the SLM output (GLFW, Dear ImGui, libepoxy)" ${HOLO_VIEWER_FOUND})
if(HOLO_BUILD_VIEWER AND NOT HOLO_VIEWER_FOUND)
  message(FATAL_ERROR "HOLO_BUILD_VIEWER=ON needs libglfw3-dev, libimgui-dev and libepoxy-dev (scripts/install-deps.sh)")
endif()

# render.backend = "vulkan" (docs/gpu.md); without it the key says so (exit 2) and the rest builds.
option(HOLO_VULKAN "Build the Vulkan backend (Vulkan loader, glslangValidator, VkFFT)" ${HOLO_VULKAN_FOUND})
if(HOLO_VULKAN AND NOT HOLO_VULKAN_FOUND)
  message(FATAL_ERROR "HOLO_VULKAN=ON needs libvulkan-dev, glslang-tools, glslang-dev, spirv-tools and libvkfft-dev 1.3 (scripts/install-deps.sh --vulkan)")
endif()

# holo batch under mpirun (docs/batch.md): built when an MPI is found (Debian: libopenmpi-dev);
# the serial batch always.
# The C API through the C++ compiler (the project enables no C), without the C++ bindings.
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI QUIET COMPONENTS CXX)
option(HOLO_MPI "Build holo batch's MPI run" ${MPI_CXX_FOUND})
if(HOLO_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "HOLO_MPI=ON needs an MPI (libopenmpi-dev, scripts/install-deps.sh --test)")
endif()
message(STATUS "holo: MPI ${MPI_CXX_VERSION} found=${MPI_CXX_FOUND}, holo batch under mpirun: ${HOLO_MPI}")

# One binary for any x86-64: no -march=native. Hot loops use Highway's runtime dispatch
# (SSE4, AVX2, AVX-512 chosen at run time).
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(HOLO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The library: every .cpp under src/holo except tests and the CLI's main.
file(GLOB_RECURSE HOLO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/holo/*.cpp)
list(FILTER HOLO_SOURCES EXCLUDE REGEX "_test\\.cpp$")
list(FILTER HOLO_SOURCES EXCLUDE REGEX "/cli/main\\.cpp$")
if(NOT HOLO_BUILD_VIEWER)
  # The window code needs GLFW, ImGui and GL; the viewer's state and worker do not.
  list(FILTER HOLO_SOURCES EXCLUDE REGEX "/view/(gl|window|slm_window)\\.cpp$")
endif()
if(NOT HOLO_VULKAN)
  list(FILTER HOLO_SOURCES EXCLUDE REGEX "/gpu/vulkan_[^/]*\\.cpp$")
endif()
add_library(holo_core STATIC ${HOLO_SOURCES})
# Position-independent, for the shared library and the Python module too (cmake/HoloInstall.cmake:
# one compile serves the executable, the tests and both shared objects); no semantic
# interposition, so that GCC inlines across the library's functions as without -fPIC.
set_target_properties(holo_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(holo_core PRIVATE -fno-semantic-interposition)
target_include_directories(holo_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(holo_core PUBLIC HOLO_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                                            HOLO_VERSION="${PROJECT_VERSION}")
target_link_libraries(holo_core PUBLIC holo::fftw3f holo::hwy TBB::tbb PNG::PNG fmt::fmt
                                       tomlplusplus::tomlplusplus Threads::Threads)
# Double-phase coding's row loop vectorises once sqrt need not set errno (its arguments are
# never negative): 8.2 ms against 16.7 ms a 1920 x 1080 channel (docs/gpu.md "Double-phase
# coding on the device").
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/holo/encode/double_phase.cpp PROPERTIES
  COMPILE_OPTIONS -fno-math-errno)
# OpenEXR's headers for the EXR writer only (the other sources compile as before); nlohmann-json
# is header-only, in the default include path, for util/json.cpp.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/holo/io/exr.cpp PROPERTIES
  INCLUDE_DIRECTORIES "${OPENEXR_INCLUDE_DIRS}")
target_link_libraries(holo_core PUBLIC ${OPENEXR_LINK_LIBRARIES})
if(HOLO_HAVE_EMBREE)
  target_link_libraries(holo_core PUBLIC embree)
  target_compile_definitions(holo_core PUBLIC HOLO_HAVE_EMBREE=1)
endif()
if(HOLO_HAVE_ASSIMP)
  target_link_libraries(holo_core PUBLIC assimp::assimp)
  target_compile_definitions(holo_core PUBLIC HOLO_HAVE_ASSIMP=1)
endif()
if(HOLO_VULKAN)
  # Shaders to SPIR-V at build time, embedded as generated headers (holo/gpu/shaders/NAME.spv.h,
  # an array kNAMESpirv, NAME the file's name without its extension, so no two shaders share
  # one; for the ray-tracing stages NAME_STAGE.spv.h, kNAMEStageSpirv). Vulkan 1.2 SPIR-V
  # (version 1.5, as the mesh and ray-tracing stages need): glslang 12's vulkan1.3 output uses
  # LocalSizeId, which would need maintenance4. Compute kernels (.comp), the mesh splat's stages
  # (.mesh, .frag) and the rays' (.rgen, .rmiss, .rchit); the .glsl files are included by them.
  set(HOLO_SHADER_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/holo/gpu/shaders)
  file(GLOB HOLO_SHADERS CONFIGURE_DEPENDS ${HOLO_SHADER_DIR}/*.comp ${HOLO_SHADER_DIR}/*.mesh
       ${HOLO_SHADER_DIR}/*.frag ${HOLO_SHADER_DIR}/*.rgen ${HOLO_SHADER_DIR}/*.rmiss ${HOLO_SHADER_DIR}/*.rchit)
  file(GLOB HOLO_SHADER_INCLUDES CONFIGURE_DEPENDS ${HOLO_SHADER_DIR}/*.glsl)
  set(HOLO_SHADER_HEADERS)
  foreach(shader ${HOLO_SHADERS})
    get_filename_component(name ${shader} NAME_WE)
    get_filename_component(stage ${shader} LAST_EXT)
    get_filename_component(shader_file ${shader} NAME)
    string(SUBSTRING ${name} 0 1 first)
    string(TOUPPER ${first} first)
    string(SUBSTRING ${name} 1 -1 rest)
    if(stage STREQUAL ".rgen" OR stage STREQUAL ".rmiss" OR stage STREQUAL ".rchit")
      string(SUBSTRING ${stage} 1 1 stageFirst)
      string(TOUPPER ${stageFirst} stageFirst)
      string(SUBSTRING ${stage} 2 -1 stageRest)
      set(name ${name}_${stageFirst}${stageRest})
      set(rest ${rest}${stageFirst}${stageRest})
      string(TOLOWER ${name} name)
    endif()
    set(header ${CMAKE_BINARY_DIR}/generated/holo/gpu/shaders/${name}.spv.h)
    # glslang's depfile names every header a shader includes (the *_math.h files shared with
    # the C++ side among them), so that a change to any of them rebuilds the shader.
    add_custom_command(OUTPUT ${header}
      COMMAND ${HOLO_GLSLANG_VALIDATOR} --quiet --target-env vulkan1.2 -I${CMAKE_CURRENT_SOURCE_DIR}/src
              --depfile ${header}.d --vn k${first}${rest}Spirv -o ${header} ${shader}
      DEPENDS ${shader} ${HOLO_SHADER_INCLUDES}
      DEPFILE ${header}.d
      COMMENT "glslangValidator ${shader_file}"
      VERBATIM)
    list(APPEND HOLO_SHADER_HEADERS ${header})
  endforeach()
  add_custom_target(holo_shaders DEPENDS ${HOLO_SHADER_HEADERS})
  # Vulkan's create-info structs are written {sType} with the rest zeroed, the API's idiom.
  file(GLOB HOLO_VULKAN_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/holo/gpu/vulkan_*.cpp)
  set_source_files_properties(${HOLO_VULKAN_SOURCES} PROPERTIES COMPILE_OPTIONS -Wno-missing-field-initializers)
  add_dependencies(holo_core holo_shaders)
  target_include_directories(holo_core PRIVATE ${CMAKE_BINARY_DIR}/generated)
  target_include_directories(holo_core SYSTEM PRIVATE ${HOLO_VKFFT_INCLUDE_DIR})
  target_link_libraries(holo_core PUBLIC Vulkan::Vulkan -Wl,--start-group ${HOLO_GLSLANG_LIBRARIES} -Wl,--end-group)
  target_compile_definitions(holo_core PUBLIC HOLO_HAVE_VULKAN=1)
endif()
if(HOLO_MPI)
  # Only the MPI run and its tests see mpi.h and HOLO_MPI; the rest of the library compiles
  # the same with or without it.
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/holo/batch/mpi_runner.cpp PROPERTIES
    INCLUDE_DIRECTORIES "${MPI_CXX_INCLUDE_DIRS}" COMPILE_DEFINITIONS "HOLO_MPI=1")
  target_link_libraries(holo_core PUBLIC ${MPI_CXX_LIBRARIES})
endif()
if(HOLO_BUILD_VIEWER)
  target_link_libraries(holo_core PUBLIC PkgConfig::IMGUI PkgConfig::GLFW3 PkgConfig::EPOXY ${CMAKE_DL_LIBS})
  target_compile_definitions(holo_core PUBLIC HOLO_HAVE_VIEWER=1)
endif()

add_executable(holo src/holo/cli/main.cpp)
target_link_libraries(holo PRIVATE holo_core CLI11::CLI11)

if(HOLO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB_RECURSE HOLO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/holo/*_test.cpp)
  add_executable(holo_tests ${HOLO_TESTS})
  target_link_libraries(holo_tests PRIVATE holo_core GTest::gtest GTest::gtest_main GTest::gmock)
  # The holo binary the CLI tests run (io/test_support.h HOLO_BINARY; HOLO_TEST_BINARY overrides it).
  target_compile_definitions(holo_tests PRIVATE HOLO_BINARY_PATH="$<TARGET_FILE:holo>")
  if(HOLO_MPI)
    set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/holo/batch/batch_test.cpp PROPERTIES
      COMPILE_DEFINITIONS "HOLO_MPI=1")
  endif()
  add_dependencies(holo_tests holo)
  include(GoogleTest)
  gtest_discover_tests(holo_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "HOLO_CACHE_DIR=${CMAKE_BINARY_DIR}/test-cache")
endif()

# Examples use only the public header include/holo/holo.h; the tests run them.
add_executable(holo_example_render_frame examples/render_frame.cpp)
target_link_libraries(holo_example_render_frame PRIVATE holo_core)
if(HOLO_BUILD_TESTS)
  add_test(NAME example.render_frame COMMAND holo_example_render_frame)
  set_tests_properties(example.render_frame PROPERTIES ENVIRONMENT "HOLO_CACHE_DIR=${CMAKE_BINARY_DIR}/test-cache")
endif()

if(HOLO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB HOLO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(HOLO_BENCH_SOURCES)
    add_executable(holo_bench ${HOLO_BENCH_SOURCES})
    target_link_libraries(holo_bench PRIVATE holo_core benchmark::benchmark benchmark::benchmark_main)
  endif()
endif()

# The Python module (docs/python.md) and the installed tree (cmake --install, cpack).
include(HoloInstall)
include(HoloPython)
