# Every tests/<area>_test.cpp is one GoogleTest binary, registered with CTest.
find_package(GTest REQUIRED)
include(GoogleTest)

# The helpers every test shares (tests/support/: images, comparisons, files and the comp
# command, scenes). It links comp and GoogleTest only: no OpenImageIO or OpenEXR.
add_library(comp_test_support STATIC support/images.cpp support/compare.cpp support/files.cpp)
target_include_directories(comp_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(comp_test_support PUBLIC comp GTest::gtest)
target_compile_definitions(comp_test_support PRIVATE COMP_EXE="$<$<TARGET_EXISTS:comp_cli>:$<TARGET_FILE:comp_cli>>")

# Tests of private units, which alone see libcomp's internal headers (src/, raster/); each
# says at its include why it reaches in. Every other test compiles against the public API.
set(COMP_PRIVATE_UNIT_TESTS
  codec8_test color_test dither_test hostile_test io_test raster_fragment_test raster_gl_state_test raster_pipeline_test raster_scene_test raster_shading_test raster_texture_test)

file(GLOB COMP_TEST_SOURCES CONFIGURE_DEPENDS *_test.cpp)
foreach(src ${COMP_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE comp comp_raster GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
  add_dependencies(${name} comp_oiio)  # loaded at run time by libcomp
  target_link_libraries(${name} PRIVATE comp_test_support)
  # Only tests that use OpenImageIO or OpenEXR themselves link them: loading Debian's
  # OpenImageIO and its ~250 libraries costs about a second per process, and CTest runs
  # every test case in a process of its own.
  file(READ ${src} test_text)
  if(test_text MATCHES "OpenImageIO|OIIO::")
    target_link_libraries(${name} PRIVATE PkgConfig::OIIO)
  endif()
  if(test_text MATCHES "<tbb/")
    target_link_libraries(${name} PRIVATE TBB::tbb)
  endif()
  if(test_text MATCHES "<libdeflate.h>")
    target_link_libraries(${name} PRIVATE PkgConfig::DEFLATE)
  endif()
  if(test_text MATCHES "<turbojpeg.h>")
    target_link_libraries(${name} PRIVATE PkgConfig::TURBOJPEG)
  endif()
  if(test_text MATCHES "<Imf|<openexr|<Imath")
    target_link_libraries(${name} PRIVATE PkgConfig::OPENEXR)
  endif()
  if(TARGET comp_expressions)
    target_link_libraries(${name} PRIVATE comp_expressions)
  endif()
  if(name IN_LIST COMP_PRIVATE_UNIT_TESTS)
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/libcomp)
    # Internal headers (io_policy.h) use TBB: a Debug build calls what Release inlines.
    target_link_libraries(${name} PRIVATE TBB::tbb)
  endif()
  target_compile_definitions(${name} PRIVATE
    COMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" COMP_BINARY_DIR="${PROJECT_BINARY_DIR}"
    COMP_EXE="$<$<TARGET_EXISTS:comp_cli>:$<TARGET_FILE:comp_cli>>")
  # examples/08-python runs under the interpreter the module was built for.
  if(name STREQUAL "examples_test" AND TARGET comp_python)
    target_compile_definitions(${name} PRIVATE COMP_PYTHON_EXE="${Python3_EXECUTABLE}"
      COMP_PYTHON_PATH="${PROJECT_BINARY_DIR}/python")
    add_dependencies(${name} comp_python)
  endif()
  # The Slurm test starts a cluster and waits on it: bounded here too, besides its own
  # timeouts on every command, so that it can never hang CI.
  # It also runs alone (RUN_SERIAL), so that its timeouts measure Slurm and not the other
  # tests.
  set(test_timeout 1500)
  set(test_serial FALSE)
  if(name STREQUAL "slurm_test")
    set(test_timeout 300)
    set(test_serial TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OCIO=" TIMEOUT ${test_timeout}
    RUN_SERIAL ${test_serial})
endforeach()

if(TARGET comp_python)
  add_subdirectory(python)
endif()

if(COMP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(COMP_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()
