// comp — reading an input file whole, safely: only regular files, never blocking, bounded.
//
// Scene files, OBJ meshes and scripts come from elsewhere; a FIFO, /dev/zero or a folder
// given by mistake (or on purpose) must fail at once with a message naming the path, not
// hang or read until memory runs out.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace comp {

// Throws IoError("<path>: cannot open the <what>: No such file or directory") or
// IoError("<path>: is a FIFO, not a regular file") (a folder, a device, a socket likewise)
// unless `path` names a regular file (symbolic links are followed). It opens the file
// without blocking, so a FIFO with no writer is refused at once. For readers that then
// open the file themselves (image libraries).
void require_regular_file(const std::string& path, std::string_view what);

// The whole of a regular file, checked as require_regular_file() checks it; a file larger
// than max_bytes is refused with IoError("<path>: the <what> is N bytes, more than the
// limit of M bytes") before any of it is read.
std::string read_file(const std::string& path, std::size_t max_bytes, std::string_view what);

}  // namespace comp
