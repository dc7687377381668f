// libFuzzer target for OBJ meshes: comp::raster::parse_obj on any text must give a mesh
// whose every triangle indexes its own vertices, or throw comp::Error — never read out of
// bounds (tinyobjloader trusts face indices), overflow or allocate past the budget.
// Build and run: tests/fuzz/README.md.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "comp/error.h"
#include "comp/limits.h"
#include "raster/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const bool budget = (comp::set_memory_budget(std::size_t(512) << 20), true);
    (void)budget;
    try {
        comp::raster::Mesh m = comp::raster::parse_obj(std::string(reinterpret_cast<const char*>(data), size), "fuzz.obj");
        const std::size_t n = m.positions.size();
        if (m.normals.size() != n || m.uvs.size() != n || m.colors.size() != n) __builtin_trap();
        for (const auto& t : m.triangles)
            for (int i : t)
                if (i < 0 || std::size_t(i) >= n) __builtin_trap();
        for (const auto& p : m.positions)
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) __builtin_trap();
    } catch (const comp::Error&) {
    }
    return 0;
}
