# libFuzzer target for the expression parser and checker (COMP_FUZZ=ON, clang only):
#
#   CXX=clang++ cmake -S . -B build-fuzz -DCOMP_FUZZ=ON && cmake --build build-fuzz --target expr_fuzz
#   build-fuzz/tests/fuzz/expr_fuzz -max_total_time=300 -max_len=4096 \
#       tests/data/scripts/good tests/data/scripts/bad
#
# The expression sources are compiled into the fuzzer itself so that they carry coverage
# instrumentation and the sanitizers; libcomp is linked as built.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "COMP_FUZZ: libFuzzer needs clang (configure with CXX=clang++); expr_fuzz is not built")
  return()
endif()
file(GLOB COMP_FUZZ_EXPR_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/expressions/src/*.cpp)
add_executable(expr_fuzz expr_fuzz.cpp ${COMP_FUZZ_EXPR_SOURCES})
target_include_directories(expr_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/expressions/include)
target_compile_options(expr_fuzz PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(expr_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(expr_fuzz PRIVATE comp comp_raster)

# --- Hostile input (issue 16): scene files and OBJ meshes --------------------------------
#
#   cmake --build build-fuzz --target scene_fuzz obj_fuzz
#   build-fuzz/tests/fuzz/scene_fuzz -max_total_time=300 -max_len=8192 fuzz-corpus/scene examples/scenes
#   build-fuzz/tests/fuzz/obj_fuzz -max_total_time=300 -max_len=8192 fuzz-corpus/obj
#
# The rasterizer's sources (and the limits and file readers it uses) are compiled into each
# target, as the expression sources are into expr_fuzz; libcomp is linked as built for
# everything else (comp_raster is not: its sources are the ones under test).
file(GLOB COMP_FUZZ_RASTER_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/libcomp/raster/*.cpp)
foreach(fuzz_target scene_fuzz obj_fuzz)
  add_executable(${fuzz_target} ${fuzz_target}.cpp ${COMP_FUZZ_RASTER_SOURCES}
    ${PROJECT_SOURCE_DIR}/libcomp/src/limits.cpp ${PROJECT_SOURCE_DIR}/libcomp/src/files.cpp)
  target_include_directories(${fuzz_target} PRIVATE ${PROJECT_SOURCE_DIR}/libcomp)
  target_compile_options(${fuzz_target} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(${fuzz_target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${fuzz_target} PRIVATE comp nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader TBB::tbb)
  add_dependencies(${fuzz_target} comp_oiio)  # textures are read through it
endforeach()

# --- Hostile input (issue 16): EXR headers and chunks through comp's fast reader ----------
#
#   cmake --build build-fuzz --target exr_fuzz
#   build-fuzz/tests/fuzz/exr_fuzz -max_total_time=300 -max_len=65536 fuzz-corpus/exr tests/fuzz/seeds/exr
#
# exr_io.cpp, its layer and part choosers and its OpenEXR fallback (and the limit and file
# checks they call) carry the instrumentation; OpenEXRCore
# is linked as Debian ships it, so a fault inside it shows as a crash in its frames.
add_executable(exr_fuzz exr_fuzz.cpp ${PROJECT_SOURCE_DIR}/libcomp/src/exr_io.cpp
  ${PROJECT_SOURCE_DIR}/libcomp/src/exr_layers.cpp ${PROJECT_SOURCE_DIR}/libcomp/src/exr_fallback.cpp
  ${PROJECT_SOURCE_DIR}/libcomp/src/limits.cpp ${PROJECT_SOURCE_DIR}/libcomp/src/files.cpp)
target_include_directories(exr_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/libcomp)
target_compile_options(exr_fuzz PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(exr_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(exr_fuzz PRIVATE comp PkgConfig::OPENEXR TBB::tbb)

# --- comp's own PNG and JPEG readers (issue 11) ---------------------------------------------
#
#   cmake --build build-fuzz --target png_fuzz jpeg_fuzz
#   build-fuzz/tests/fuzz/png_fuzz -max_total_time=300 -max_len=65536 fuzz-corpus/png tests/fuzz/seeds/png
#   build-fuzz/tests/fuzz/jpeg_fuzz -max_total_time=300 -max_len=65536 fuzz-corpus/jpeg tests/fuzz/seeds/jpeg
#
# What comp adds around libspng and libjpeg (rows into bands, the colour and alpha policy)
# is compiled into each target; the libraries' decoders are Debian's, as comp runs them.
set(COMP_FUZZ_CODEC_SOURCES ${PROJECT_SOURCE_DIR}/libcomp/src/codec8.cpp ${PROJECT_SOURCE_DIR}/libcomp/src/png_io.cpp
  ${PROJECT_SOURCE_DIR}/libcomp/src/jpeg_io.cpp ${PROJECT_SOURCE_DIR}/libcomp/src/io_policy.cpp)
foreach(fuzz_target png_fuzz jpeg_fuzz)
  add_executable(${fuzz_target} codec_fuzz.cpp ${COMP_FUZZ_CODEC_SOURCES})
  target_include_directories(${fuzz_target} PRIVATE ${PROJECT_SOURCE_DIR}/libcomp/src)
  target_compile_options(${fuzz_target} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(${fuzz_target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${fuzz_target} PRIVATE comp PkgConfig::SPNG PkgConfig::JPEG TBB::tbb)
endforeach()
target_compile_definitions(jpeg_fuzz PRIVATE COMP_FUZZ_JPEG)

# --- Deep EXRs through comp's deep reader (issue 16) ------------------------------------------
#
#   cmake --build build-fuzz --target deep_fuzz
#   build-fuzz/tests/fuzz/deep_fuzz -max_total_time=300 -max_len=65536 fuzz-corpus/deep tests/fuzz/seeds/deep
#
# The deep readers (the C++ API's and OpenEXRCore's chunk reader with its inflate), the
# band-by-band operations and the deep operations they feed (flatten) carry the
# instrumentation; OpenEXR's deep API is Debian's, as comp runs it.
add_executable(deep_fuzz deep_fuzz.cpp ${PROJECT_SOURCE_DIR}/libcomp/src/deep_exr.cpp
  ${PROJECT_SOURCE_DIR}/libcomp/src/deep_core.cpp ${PROJECT_SOURCE_DIR}/libcomp/src/exr_zip.cpp
  ${PROJECT_SOURCE_DIR}/libcomp/src/deep_stream.cpp
  ${PROJECT_SOURCE_DIR}/libcomp/src/deep.cpp ${PROJECT_SOURCE_DIR}/libcomp/src/limits.cpp)
target_include_directories(deep_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/libcomp)
target_compile_options(deep_fuzz PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_link_options(deep_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(deep_fuzz PRIVATE comp PkgConfig::OPENEXR PkgConfig::DEFLATE PkgConfig::ISAL TBB::tbb)
