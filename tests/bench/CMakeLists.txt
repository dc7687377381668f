# Benchmark harnesses: plain programs that print tables of speed next to error. They are
# built with the project but never run by CTest (speed is shown, not asserted).
file(GLOB COMP_BENCH_SOURCES CONFIGURE_DEPENDS *_bench.cpp)
foreach(src ${COMP_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE comp comp_raster TBB::tbb PkgConfig::OIIO PkgConfig::OPENEXR nlohmann_json::nlohmann_json)
  add_dependencies(${name} comp_oiio)
  if(TARGET comp_expressions)
    target_link_libraries(${name} PRIVATE comp_expressions)
  endif()
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/libcomp ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE COMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    COMP_EXE="$<$<TARGET_EXISTS:comp_cli>:$<TARGET_FILE:comp_cli>>")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()

# deep_bench's comp side, linking only libcomp (OpenImageIO's ~250 libraries would cost it
# about a second and 120 MB that the comp command never pays).
add_executable(deep_merge deep_merge_main.cpp)
target_link_libraries(deep_merge PRIVATE comp)
set_target_properties(deep_merge PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
add_dependencies(deep_bench deep_merge)
# The rasterizer's OpenGL peer: Mesa's llvmpipe through OSMesa (libosmesa6-dev), linked into
# raster_bench only, and only when installed.
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
if(OSMESA_FOUND)
  target_sources(raster_bench PRIVATE gl_peer.cpp)
  target_link_libraries(raster_bench PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(raster_bench PRIVATE COMP_HAVE_OSMESA=1)
endif()
