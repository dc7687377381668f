// comp::raster — a scene file's text into a JSON value, safely: nesting is held to
// limits::max_json_depth while parsing (so no later walk of a value can run off the stack),
// and nlohmann's exceptions become comp errors that name the file and the JSON path that
// was being read (and, for a syntax error, nlohmann's line and column).
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace comp::raster {

// Throws comp::Error "<source>: objects[0].radius: invalid JSON: number overflow parsing
// '1e999'" and the like; "<source>: (top level): invalid JSON: parse error at line 1,
// column 30: ... (while reading objects[1])" for a syntax error.
nlohmann::json parse_scene_json(const std::string& text, const std::string& source);

}  // namespace comp::raster
