// libFuzzer target for scene files: comp::raster::parse_scene on any text must give a scene
// or throw comp::Error — never crash, hang, recurse without bound or allocate past the
// budget. A scene small enough to draw quickly is rendered too (every pass), so that what
// the parser lets through (huge, tiny or degenerate numbers) is exercised in the pipeline.
// Build and run: tests/fuzz/README.md.
#include <cstddef>
#include <cstdint>
#include <string>

#include "comp/error.h"
#include "comp/limits.h"
#include "comp/raster/render.h"
#include "raster/scene.h"

namespace {

// Small enough to render in a few milliseconds.
bool quick_to_render(const comp::raster::Scene& s) {
    if (std::int64_t(s.width) * s.height > 64 * 64 || s.samples > 4) return false;
    std::size_t triangles = 0;
    for (const auto& o : s.objects) triangles += o.mesh->triangles.size();
    for (const auto& l : s.lights)
        if (l.shadow.enabled && l.shadow.size > 64) return false;
    return triangles <= 4096;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    // A budget below libFuzzer's default -rss_limit_mb (2 GB), so that an input asking for
    // more is refused by comp's own check (which is what is being tested), not by libFuzzer.
    static const bool budget = (comp::set_memory_budget(std::size_t(512) << 20), true);
    (void)budget;
    using namespace comp::raster;
    try {
        auto scene = parse_scene(std::string(reinterpret_cast<const char*>(data), size), "fuzz/scene.json");
        if (!quick_to_render(*scene)) return 0;
        for (Pass pass : {Pass::Color, Pass::Shadow, Pass::Matte, Pass::Depth}) {
            comp::Box extent = render_extent(*scene, {.pass = pass, .threads = 1});
            comp::Image image = render(*scene, {.pass = pass, .threads = 1});
            if (image.data() != extent) __builtin_trap();  // render() and render_extent() must agree
        }
    } catch (const comp::Error&) {
    }
    return 0;
}
