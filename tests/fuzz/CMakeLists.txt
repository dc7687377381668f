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
