# libFuzzer targets for the parsers holo owns (docs/robustness.md "Fuzzing"), built by
#   cmake -S . -B build/fuzz -G Ninja -DHOLO_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++-14
# (scripts/fuzz.sh). Only the parsers' sources and what they call are compiled, with
# -fsanitize=fuzzer-no-link,address,undefined; each target links -fsanitize=fuzzer.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "HOLO_FUZZ=ON needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()
# -O1 with line tables: what libFuzzer's documentation suggests, and a third less compile time
# than -O2 -g (the build is part of CI).
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -gline-tables-only -DNDEBUG")
set(HOLO_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

set(HOLO_FUZZ_PARSER_SOURCES
  core/options.cpp core/slm.cpp encode/lut.cpp io/cleanup.cpp io/exr.cpp io/file.cpp io/hologram_ply.cpp
  io/image.cpp io/npy.cpp io/phase_maps.cpp io/ply.cpp io/png.cpp scene/camera.cpp scene/demo.cpp scene/import_guard.cpp scene/load.cpp
  scene/png_texture.cpp scene/scene.cpp util/config.cpp util/error.cpp util/json.cpp)
list(TRANSFORM HOLO_FUZZ_PARSER_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/src/holo/)
add_library(holo_fuzz_parsers STATIC ${HOLO_FUZZ_PARSER_SOURCES})
target_include_directories(holo_fuzz_parsers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(holo_fuzz_parsers PUBLIC ${HOLO_FUZZ_FLAGS} -fsanitize=fuzzer-no-link)
target_link_options(holo_fuzz_parsers PUBLIC -fsanitize=address,undefined)
target_link_libraries(holo_fuzz_parsers PUBLIC TBB::tbb PNG::PNG fmt::fmt tomlplusplus::tomlplusplus
                                               holo::openexr nlohmann_json::nlohmann_json assimp::assimp
                                               Threads::Threads)
target_compile_definitions(holo_fuzz_parsers PUBLIC HOLO_HAVE_ASSIMP=1 HOLO_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

set(HOLO_FUZZ_TARGETS)
function(holo_fuzz_target name source)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/${source})
  target_link_libraries(fuzz_${name} PRIVATE holo_fuzz_parsers)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(HOLO_FUZZ_TARGETS ${HOLO_FUZZ_TARGETS} fuzz_${name} PARENT_SCOPE)
endfunction()
foreach(name ply_points hologram_ply npy exr png lut toml set json render_folder)
  holo_fuzz_target(${name} ${name}.cpp)
endforeach()
foreach(format ply obj gltf)
  holo_fuzz_target(scene_${format} scene.cpp)
  target_compile_definitions(fuzz_scene_${format} PRIVATE HOLO_FUZZ_SCENE_EXTENSION=".${format}")
endforeach()
add_custom_target(holo_fuzz DEPENDS ${HOLO_FUZZ_TARGETS})
