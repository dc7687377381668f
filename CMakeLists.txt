cmake_minimum_required(VERSION 3.20)
project(comp VERSION 0.1.0 DESCRIPTION "Porter-Duff compositing: library, language and command" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(COMP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(COMP_BUILD_BENCH "Build the benchmark harness (tests/bench)" ON)
option(COMP_NATIVE "Compile for this machine's CPU (-march=native); off for portable builds" OFF)
option(COMP_FUZZ "Build the libFuzzer parser target (needs clang)" OFF)

# The Python module (`import comp`, libcomp/python): on by default when Python 3's headers
# and pybind11 are found. Debian's interpreter unless told otherwise, so that another
# python3 first on PATH (pyenv, a venv) does not pick headers the module cannot load into.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
endif()
find_package(Python3 3.8 QUIET COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(COMP_PYTHON_FOUND ON)
else()
  set(COMP_PYTHON_FOUND OFF)
endif()
option(COMP_PYTHON "Build the Python module (needs python3-dev and pybind11-dev)" ${COMP_PYTHON_FOUND})
if(COMP_PYTHON AND NOT COMP_PYTHON_FOUND)
  message(FATAL_ERROR "COMP_PYTHON is ON but Python 3 development files or pybind11 were not found "
                      "(Debian: python3-dev pybind11-dev; scripts/deps.sh installs them)")
endif()

include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Debian 12's OpenImageIOConfig.cmake names a missing /usr/include/opencv4 and OpenColorIO
# ships no CMake config, so the image libraries come through pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)
pkg_check_modules(OPENEXR REQUIRED IMPORTED_TARGET OpenEXR)
# PNG and JPEG without OpenImageIO on the hot path (libcomp/src/codec8.h).
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET spng)
pkg_check_modules(JPEG REQUIRED IMPORTED_TARGET libjpeg)
# TurboJPEG only makes test inputs (tests/codec8_test.cpp); libcomp streams through libjpeg.
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
# ZIP EXR chunks inflated by libdeflate, 2-3x zlib (libcomp/src/exr_zip.h).
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# ZIP EXR chunks deflated by ISA-L's igzip by default, ~4x libdeflate (libcomp/src/exr_zip.h).
pkg_check_modules(ISAL REQUIRED IMPORTED_TARGET libisal)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tinyobjloader REQUIRED)

# Warnings on everywhere. No FMA contraction: fused and eager evaluation must round the
# same way, and results must not depend on which CPU built them.
add_compile_options(-Wall -Wextra -ffp-contract=off)
# Except one: GCC 12 warns about every member a designated initializer ({.depth = "1/z"})
# leaves out, though leaving the rest at their defaults is what designated initializers are
# for; the options structs' members all have defaults.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-Wno-missing-field-initializers)
endif()
if(COMP_NATIVE)
  add_compile_options(-march=native)
endif()

add_subdirectory(libcomp)
add_subdirectory(expressions)
add_subdirectory(cli)
if(COMP_PYTHON)
  add_subdirectory(libcomp/python)
endif()

if(COMP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# --- install: `find_package(comp)` then link comp::comp (comp::raster to render scenes) ---
include(CMakePackageConfigHelpers)
install(EXPORT compTargets NAMESPACE comp:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/comp)
configure_package_config_file(cmake/compConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/compConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/comp)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/compConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/compConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/compConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/comp)

# --- pkg-config: `pkg-config --cflags --libs comp` (comp-raster, comp-expressions beside it;
# the same libraries as comp::comp, comp::raster, comp::expressions; C++20 headers) ---
file(RELATIVE_PATH PC_PREFIX_FROM_PCDIR ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
string(REGEX REPLACE "/$" "" PC_PREFIX_FROM_PCDIR "${PC_PREFIX_FROM_PCDIR}")
foreach(pc comp comp-raster comp-expressions)
  set(PC_NAME ${pc})
  string(REPLACE "-" "_" PC_LIB ${pc})
  if(pc STREQUAL "comp")
    set(PC_REQUIRES "")
    set(PC_DESCRIPTION "Porter-Duff compositing: images, operators, fused evaluation, I/O, colour")
  elseif(pc STREQUAL "comp-raster")
    set(PC_REQUIRES "comp = ${PROJECT_VERSION}")
    set(PC_DESCRIPTION "comp's rasterizer: scene files rendered to layers")
  else()
    set(PC_REQUIRES "comp = ${PROJECT_VERSION}")
    set(PC_DESCRIPTION "comp's expression language: scripts compiled and evaluated")
  endif()
  configure_file(cmake/comp.pc.in ${CMAKE_CURRENT_BINARY_DIR}/${pc}.pc @ONLY)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/${pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()

# --- the docs --help points to (share/doc/comp) ---
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
