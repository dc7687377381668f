// Rasterizer speed against quality: for each example scene, the render time (median of 3)
// and the error against a high-quality render of the same scene (64 samples per pixel,
// 4096^2 shadow maps) for sample counts 1, 4, 16 and shadow-map sizes 256, 1024, 2048.
// Error is over every pixel of the frame and all four channels (premultiplied, linear).
// Times are wall and process-CPU milliseconds, medians of 3 renders.
//
//     raster_bench [scene.json ...] [--threads N]
// Without scene arguments it runs the scenes in examples/scenes (relative to the working
// directory).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "comp/raster/render.h"
#include "raster/scene.h"  // private: varies a parsed scene's shadow-map size, which only the scene model holds

using namespace comp::raster;

// The bench targets get no source-dir definition, so by default the scenes are found from
// the working directory: run it from the repository root, or name the scenes.
#ifdef COMP_SOURCE_DIR
#define COMP_BENCH_SCENES COMP_SOURCE_DIR "/examples/scenes"
#else
#define COMP_BENCH_SCENES "examples/scenes"
#endif

namespace {

struct Error {
    double max = 0, mean = 0;
};

Error compare(const comp::Image& a, const comp::Image& b) {
    Error e;
    const comp::Box& d = a.display();
    double sum = 0;
    for (int y = d.y0; y < d.y1; ++y)
        for (int x = d.x0; x < d.x1; ++x) {
            comp::Pixel p = a.at(x, y), q = b.at(x, y);
            for (int c = 0; c < 4; ++c) {
                double diff = std::abs(double(p[c]) - double(q[c]));
                e.max = std::max(e.max, diff);
                sum += diff;
            }
        }
    e.mean = sum / (double(d.area()) * 4);
    return e;
}

Scene with_map_size(const Scene& s, int size) {
    Scene r = s;
    for (Light& l : r.lights) l.shadow.size = size;
    return r;
}

struct Timing {
    double wall_ms, cpu_ms;  // medians of 3
};

// Wall time and process CPU time (all threads): on a shared, loaded machine the CPU time is
// the steadier measure of the work done.
Timing median_ms(const Scene& s, const RenderRequest& req, comp::Image& out) {
    std::vector<double> wall, cpu;
    for (int i = 0; i < 3; ++i) {
        auto t0 = std::chrono::steady_clock::now();
        std::clock_t c0 = std::clock();
        out = render(s, req);
        cpu.push_back(double(std::clock() - c0) * 1000.0 / CLOCKS_PER_SEC);
        wall.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(wall.begin(), wall.end());
    std::sort(cpu.begin(), cpu.end());
    return {wall[1], cpu[1]};
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> scenes;
    int threads = 0;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
        else scenes.push_back(argv[i]);
    }
    if (scenes.empty())
        for (const char* n : {"blending", "transparent", "shadow", "planet"})
            scenes.push_back(std::string(COMP_BENCH_SCENES) + "/" + n + ".json");

    std::printf("%-18s %-7s %7s %6s %10s %10s %10s %10s\n", "scene", "pass", "samples", "map", "wall_ms", "cpu_ms",
                "max_err", "mean_err");
    for (const auto& path : scenes) {
        auto scene = load_scene(path);
        bool shadows = false;
        for (const Light& l : scene->lights) shadows |= l.shadow.enabled;
        std::string name = path.substr(path.find_last_of('/') + 1);
        std::vector<Pass> passes = {Pass::Color};
        if (shadows) passes.push_back(Pass::Shadow);
        for (Pass pass : passes) {
            RenderRequest req;
            req.pass = pass;
            req.threads = threads;
            req.samples = 64;
            Scene ref_scene = with_map_size(*scene, 4096);
            comp::Image ref;
            Timing rt = median_ms(ref_scene, req, ref);
            std::printf("%-18s %-7s %7d %6s %10.1f %10.1f %10s %10s\n", name.c_str(), std::string(pass_name(pass)).c_str(),
                        64, shadows ? "4096" : "-", rt.wall_ms, rt.cpu_ms, "(ref)", "(ref)");
            std::vector<int> maps = shadows ? std::vector<int>{256, 1024, 2048} : std::vector<int>{0};
            for (int map : maps) {
                Scene s = map ? with_map_size(*scene, map) : *scene;
                for (int n : {1, 4, 16}) {
                    req.samples = n;
                    comp::Image img;
                    Timing t = median_ms(s, req, img);
                    Error e = compare(img, ref);
                    std::printf("%-18s %-7s %7d %6s %10.1f %10.1f %10.5f %10.6f\n", name.c_str(),
                                std::string(pass_name(pass)).c_str(), n, map ? std::to_string(map).c_str() : "-", t.wall_ms,
                                t.cpu_ms, e.max, e.mean);
                }
            }
        }
    }
    return 0;
}
