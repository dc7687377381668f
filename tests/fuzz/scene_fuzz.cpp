// libFuzzer target for scene files: comp::raster::parse_scene on any text must give a scene
// or throw comp::Error — never crash, hang, recurse without bound or allocate past the
// budget. Every scene that parses is also rendered, shrunk to a tiny frame, in every pass,
// so that what the parser lets through (huge, tiny or degenerate numbers) goes through the
// pipeline too.
// Build and run: tests/fuzz/README.md.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>

#include "comp/error.h"
#include "comp/limits.h"
#include "comp/raster/render.h"
#include "raster/scene.h"

namespace {

// The scene shrunk to a frame of at most 32 x 32 pixels, 4 samples and shadow maps of 32
// texels, and no more than 4096 triangles, so that any scene renders in milliseconds (the
// projection was fixed at parse time, so a smaller viewport shows the same picture).
bool shrink(comp::raster::Scene& s) {
    std::size_t triangles = 0;
    for (const auto& o : s.objects) triangles += o.mesh->triangles.size();
    if (triangles > 4096) return false;
    s.width = std::min(s.width, 32);
    s.height = std::min(s.height, 32);
    s.samples = std::min(s.samples, 4);
    for (auto& l : s.lights) l.shadow.size = std::min(l.shadow.size, 32);
    return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    // A budget below libFuzzer's default -rss_limit_mb (2 GB), so that an input asking for
    // more is refused by comp's own check (which is what is being tested), not by libFuzzer.
    static const bool budget = (comp::set_memory_budget(std::size_t(512) << 20), true);
    (void)budget;
    using namespace comp::raster;
    try {
        Scene scene = *parse_scene(std::string(reinterpret_cast<const char*>(data), size), "fuzz/scene.json");
        if (!shrink(scene)) return 0;
        for (Pass pass : {Pass::Color, Pass::Shadow, Pass::Matte, Pass::Depth}) {
            RenderRequest request;
            request.pass = pass;
            request.threads = 1;
            const RenderPlan planned = plan(scene, request);
            const comp::Image image = planned.draw();
            // The extent the Graph is built with before drawing is the one drawn.
            if (image.data() != planned.extent()) __builtin_trap();
        }
    } catch (const comp::Error&) {
    }
    return 0;
}
