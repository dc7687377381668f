// comp::raster — an OBJ file's text checked before tinyobjloader parses it.
//
// tinyobjloader trusts a face's indices (it reads vertex positions through them while
// triangulating) and resolves a negative index past the start to -1, which reads as "no
// normal"; it also builds every tag ('t') line's arrays, up to 8192 entries each, and
// overflows an int on an exponent of ten digits. So before it sees the text, every face
// index is resolved as OBJ defines it (1-based; negative counts back from the last one
// defined so far) and checked against what exists at that line, exponents are checked,
// and the lines comp does not use that tinyobjloader mishandles (tags 't', skin weights
// 'vw') are turned into comments.
#pragma once

#include <cstddef>
#include <string>

namespace comp::raster {

struct ObjCounts {
    std::size_t positions = 0, normals = 0, texcoords = 0;  // 'v', 'vn' and 'vt' lines
    std::size_t corners = 0;    // vertices of all faces together
    std::size_t triangles = 0;  // after triangulation (a face of n corners makes n - 2)
};

// Throws IoError("<path>: line 12: face corner 2: normal index -5 is out of range (3
// normals so far)") and the like; rewrites the lines described above in `text`.
ObjCounts scan_obj(std::string& text, const std::string& path);

}  // namespace comp::raster
