# examples/render_frame.cpp as a project outside holo, against an installed holo:
#   cmake -S examples/installed -B /tmp/render_frame -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.25)
project(holo_render_frame LANGUAGES CXX)
find_package(holo 0.1 REQUIRED)
add_executable(render_frame ${CMAKE_CURRENT_SOURCE_DIR}/../render_frame.cpp)
target_link_libraries(render_frame PRIVATE holo::holo)
