# Programs that use comp as an installed library: find_package(comp), then link comp::comp
# (images, operators, I/O), comp::expressions (scripts) or comp::raster (scene files).
#
#   cmake --install build --prefix "$PWD/comp-prefix"
#   cmake -S examples/07-cpp-api -B build-07 -DCMAKE_PREFIX_PATH="$PWD/comp-prefix"
#   cmake --build build-07
#   ./build-07/over fg.png bg.png out.png
#   ./build-07/script 'A over B' out.png A=fg.png B=bg.png
#
# Without CMake, the same through pkg-config (comp.pc, comp-expressions.pc, comp-raster.pc):
#   export PKG_CONFIG_PATH="$PWD/comp-prefix/lib/pkgconfig"
#   c++ -std=c++20 over.cpp $(pkg-config --cflags --libs comp) -o over
#   c++ -std=c++20 script.cpp $(pkg-config --cflags --libs comp-expressions) -o script
cmake_minimum_required(VERSION 3.20)
project(comp_over_example LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(comp REQUIRED)

add_executable(over over.cpp)
target_link_libraries(over PRIVATE comp::comp)

add_executable(script script.cpp)
target_link_libraries(script PRIVATE comp::expressions)
