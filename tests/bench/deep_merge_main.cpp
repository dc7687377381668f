// deep_bench's comp side: deep_merge A.exr B.exr OUT.exr merges two deep EXRs and writes
// the flattened result as a float EXR, band by band (comp::merge_flatten_files). A program of its own that links only libcomp,
// as the comp command does, so its time and peak memory are not OpenImageIO's start-up.
#include <cstdio>
#include <exception>

#include "comp/deep.h"
#include "comp/io.h"

int main(int argc, char** argv) {
    if (argc != 4) {
        std::fprintf(stderr, "usage: deep_merge A.exr B.exr OUT.exr\n");
        return 2;
    }
    try {
        comp::WriteOptions options;
        options.data_type = "float";
        options.compression = "zips";
        comp::merge_flatten_files({argv[1], argv[2]}, argv[3], options);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "deep_merge: %s\n", e.what());
        return 1;
    }
    return 0;
}
