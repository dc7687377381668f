// Scenes in tests: rendering a scene given as JSON text. Inline, so that only the tests
// that render link the rasterizer.
#pragma once

#include <string>

#include "comp/image.h"
#include "comp/raster/render.h"

namespace comp::test {

// Parses `json` (messages name it "test.json"; relative files resolve against the current
// folder) and renders it.
inline Image render_text(const std::string& json, const comp::raster::RenderRequest& request = {}) {
    return comp::raster::render(*comp::raster::parse_scene(json, "test.json"), request);
}

}  // namespace comp::test
