# libcomp: the image type, the operator table, evaluation, I/O and colour (comp), and the
# rasterizer (raster/, comp_raster). Sources are globbed so each area can grow without
# editing here.
file(GLOB COMP_SOURCES CONFIGURE_DEPENDS src/*.cpp)

# The OpenColorIO config comp falls back to when $OCIO is unset, compiled in so the
# library needs no data files at run time.
set(COMP_OCIO_CONFIG ${CMAKE_CURRENT_SOURCE_DIR}/ocio/config.ocio)
set(COMP_OCIO_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/comp_builtin_ocio.h)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${COMP_OCIO_CONFIG})
file(READ ${COMP_OCIO_CONFIG} COMP_OCIO_TEXT)
file(CONFIGURE OUTPUT ${COMP_OCIO_HEADER}
  CONTENT "#pragma once\nstatic const char* const comp_builtin_ocio_config = R\"comp_ocio(@COMP_OCIO_TEXT@)comp_ocio\";\n"
  @ONLY)

# comp/version.h: the project version (CMakeLists.txt) as macros, beside comp::version().
set(COMP_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/include/comp/version.h)
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.h.in ${COMP_VERSION_HEADER} @ONLY)

add_library(comp SHARED ${COMP_SOURCES})
add_library(comp::comp ALIAS comp)
target_include_directories(comp
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(comp PRIVATE PkgConfig::OCIO PkgConfig::OPENEXR PkgConfig::SPNG PkgConfig::JPEG PkgConfig::DEFLATE PkgConfig::ISAL TBB::tbb
  ${CMAKE_DL_LIBS})
target_compile_options(comp PRIVATE -O3)
set_target_properties(comp PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

install(TARGETS comp EXPORT compTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

# The rasterizer, a library of its own (comp::raster, header comp/raster/render.h): scene
# files are JSON and meshes OBJ, and only a program that renders should load those parsers.
file(GLOB COMP_RASTER_SOURCES CONFIGURE_DEPENDS raster/*.cpp)
add_library(comp_raster SHARED ${COMP_RASTER_SOURCES})
add_library(comp::raster ALIAS comp_raster)
target_include_directories(comp_raster PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(comp_raster PUBLIC comp
  PRIVATE TBB::tbb nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader)
target_compile_options(comp_raster PRIVATE -O3)
set_target_properties(comp_raster PROPERTIES EXPORT_NAME raster
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
install(TARGETS comp_raster EXPORT compTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})

# Everything OpenImageIO does for comp lives in a module that libcomp loads on first use
# (src/oiio_module.cpp), from the folder libcomp.so is in: Debian's OpenImageIO costs about a second and
# 120 MB of libraries per process, which EXR-only work should not pay.
add_library(comp_oiio MODULE oiio/oiio_io.cpp)
set_target_properties(comp_oiio PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(comp_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(comp_oiio PRIVATE comp PkgConfig::OIIO TBB::tbb)
target_compile_options(comp_oiio PRIVATE -O3)
install(TARGETS comp_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/comp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${COMP_VERSION_HEADER} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/comp)

# The span kernels are compiled once per instruction set and picked at run time by CPU
# (ops.cpp), so a portable build still runs AVX-512 code where it exists.
set_source_files_properties(src/kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
set_source_files_properties(src/kernels_avx512.cpp PROPERTIES COMPILE_OPTIONS "-mavx512f;-mprefer-vector-width=512")
