# A program that uses comp as an installed library: find_package(comp) and link comp::comp.
#
#   cmake --install build --prefix /tmp/comp-prefix
#   cmake -S examples/07-cpp-api -B build-07 -DCMAKE_PREFIX_PATH=/tmp/comp-prefix
#   cmake --build build-07
#   ./build-07/over fg.png bg.png out.png
cmake_minimum_required(VERSION 3.20)
project(comp_over_example LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(comp REQUIRED)

add_executable(over over.cpp)
target_link_libraries(over PRIVATE comp::comp)
