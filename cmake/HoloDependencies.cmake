# Finds holo's dependencies, all from Debian packages (scripts/install-deps.sh installs them).
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(PNG REQUIRED)
find_package(TBB REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)

# FFTW3 single precision with its threads library (Debian ships pkg-config files only).
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
find_library(FFTW3F_THREADS_LIBRARY NAMES fftw3f_threads REQUIRED)
add_library(holo::fftw3f INTERFACE IMPORTED)
target_link_libraries(holo::fftw3f INTERFACE PkgConfig::FFTW3F ${FFTW3F_THREADS_LIBRARY})

# Google Highway for runtime-dispatched SIMD.
find_package(hwy QUIET)
if(TARGET hwy::hwy)
  add_library(holo::hwy ALIAS hwy::hwy)
else()
  pkg_check_modules(HWY REQUIRED IMPORTED_TARGET libhwy)
  add_library(holo::hwy ALIAS PkgConfig::HWY)
endif()

# Embree 3 (ray tracing) and assimp (scene loading): needed by the scene stages.
find_package(embree 3 QUIET)
set(HOLO_HAVE_EMBREE ${embree_FOUND})
find_package(assimp QUIET)
set(HOLO_HAVE_ASSIMP ${assimp_FOUND})
message(STATUS "holo: Embree ${embree_VERSION} found=${embree_FOUND}, assimp ${assimp_VERSION} found=${assimp_FOUND}")

# The viewer (holo view, holo slm): GLFW 3, Dear ImGui with its GLFW and OpenGL 3 backends
# (Debian's libimgui-dev ships them inside libimgui.a), libepoxy for the GL entry points.
pkg_check_modules(GLFW3 QUIET IMPORTED_TARGET glfw3)
pkg_check_modules(IMGUI QUIET IMPORTED_TARGET imgui)
pkg_check_modules(EPOXY QUIET IMPORTED_TARGET epoxy)
set(HOLO_VIEWER_FOUND OFF)
if(GLFW3_FOUND AND IMGUI_FOUND AND EPOXY_FOUND)
  find_file(HOLO_IMGUI_GLFW_BACKEND backends/imgui_impl_glfw.h PATHS ${IMGUI_INCLUDE_DIRS} NO_DEFAULT_PATH)
  find_file(HOLO_IMGUI_GL3_BACKEND backends/imgui_impl_opengl3.h PATHS ${IMGUI_INCLUDE_DIRS} NO_DEFAULT_PATH)
  if(HOLO_IMGUI_GLFW_BACKEND AND HOLO_IMGUI_GL3_BACKEND)
    set(HOLO_VIEWER_FOUND ON)
  endif()
endif()
message(STATUS "holo: viewer libraries GLFW ${GLFW3_VERSION}, Dear ImGui ${IMGUI_VERSION}, libepoxy ${EPOXY_VERSION} found=${HOLO_VIEWER_FOUND}")

# The Vulkan backend (docs/gpu.md): the loader and headers, glslangValidator for the shaders
# (compiled at build time), VkFFT 1.3 (header-only; bookworm-backports) and the glslang static
# libraries VkFFT's run-time shader compiler links against. Their pkg-config file omits SPIRV
# and SPIRV-Tools, so the link group is spelled out.
find_package(Vulkan QUIET)
find_program(HOLO_GLSLANG_VALIDATOR glslangValidator)
find_path(HOLO_VKFFT_INCLUDE_DIR vkFFT.h)
set(HOLO_GLSLANG_LIBRARIES)
set(HOLO_GLSLANG_FOUND TRUE)
foreach(lib SPIRV SPIRV-Tools-opt SPIRV-Tools glslang MachineIndependent OSDependent GenericCodeGen OGLCompiler
            glslang-default-resource-limits)
  find_library(HOLO_GLSLANG_LIB_${lib} NAMES ${lib})
  if(HOLO_GLSLANG_LIB_${lib})
    list(APPEND HOLO_GLSLANG_LIBRARIES ${HOLO_GLSLANG_LIB_${lib}})
  else()
    set(HOLO_GLSLANG_FOUND FALSE)
  endif()
endforeach()
set(HOLO_VULKAN_FOUND FALSE)
if(Vulkan_FOUND AND HOLO_GLSLANG_VALIDATOR AND HOLO_VKFFT_INCLUDE_DIR AND HOLO_GLSLANG_FOUND)
  set(HOLO_VULKAN_FOUND TRUE)
endif()
message(STATUS "holo: Vulkan backend dependencies found=${HOLO_VULKAN_FOUND} (loader ${Vulkan_FOUND}, "
               "glslangValidator '${HOLO_GLSLANG_VALIDATOR}', VkFFT '${HOLO_VKFFT_INCLUDE_DIR}', glslang libs ${HOLO_GLSLANG_FOUND})")

# JSON (timings.json, holo bench --json, eval tables; util/json.h wraps it) and the EXR writer.
find_package(nlohmann_json 3 REQUIRED)
# OpenEXR through pkg-config: Debian's Imath CMake files name a Python module that is not
# installed, and CMake warns about it on every configure.
pkg_check_modules(OPENEXR REQUIRED IMPORTED_TARGET OpenEXR>=3)
add_library(holo::openexr ALIAS PkgConfig::OPENEXR)
