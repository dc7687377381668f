// Rasterizer speed against quality, two tables.
//
// 1. Samples and map size: for each example scene, the render time (median of 3) and the
//    error against a high-quality render of the same scene (64 samples per pixel, 4096^2
//    shadow maps) for sample counts 1, 4, 16 and shadow-map sizes 256, 1024, 2048. Error is
//    over every pixel of the frame and all four channels (premultiplied, linear). Times are
//    wall and process-CPU milliseconds, medians of 3 renders.
// 2. comp against OpenGL (built when OSMesa is installed): four scenes at 512^2 and 2048^2,
//    1 and 2 threads, comp's render() against Mesa's llvmpipe drawing the same scene
//    (gl_peer.h), medians of --reps timed draws, with comp's error against llvmpipe's image.
//
//     raster_bench [scene.json ...] [--threads N]       table 1
//     raster_bench --versus-gl [--reps N] [--plot-data F] [name ...]
//                                                       table 2, as markdown; F: its rows as
//                                                       tab-separated values for raster_plot.gp;
//                                                       names (fog_floor, shadow, ...): only those scenes
//     raster_bench --composite [--reps N]               table 3, as markdown
//
// 3. Render + composite, end to end: `render(scene) over plate` written to an uncompressed
//    float EXR at 2048^2 on 2 threads, the render drawn whole and then composited (what a
//    sequence does, and every frame did before) against drawn a band at a time into the
//    composite (comp::stream over RenderPlan::bands, what a one-frame command does), with
//    what each held at its peak and the largest difference between the two files.
// Without scene arguments it runs the scenes in examples/scenes (relative to the working
// directory).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "comp/graph.h"
#include "comp/io.h"
#include "comp/raster/render.h"
#include "comp/stream.h"
#include "raster/scene.h"  // private: varies a parsed scene's shadow-map size, which only the scene model holds
#ifdef COMP_HAVE_OSMESA
#include "bench/gl_peer.h"
#endif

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

struct GlScene {
    const char* label;
    std::string path;
};

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// Table 3's two ways of writing `render over plate`: each returns the bytes it held at its
// peak (images and band buffers; the shadow maps, the same in both, are not counted).
std::size_t composite_whole(const RenderPlan& plan, const comp::Image& plate, const std::string& out,
                            const comp::WriteOptions& wo) {
    const comp::Image layer = plan.draw();
    comp::Graph g;
    const comp::NodeId root = g.binary(comp::BinaryOp::Over, g.input(layer), g.input(plate));
    const comp::Image result = g.evaluate(root);
    comp::write(result, out, wo);
    return (layer.pixel_count() + result.pixel_count()) * 16;
}

std::size_t composite_streamed(const RenderPlan& plan, const comp::Image& plate, const std::string& out,
                               const comp::WriteOptions& wo) {
    std::unique_ptr<comp::BandSource> layer = plan.bands();
    comp::ImageSource plate_source(plate);
    comp::Image layer_band(layer->display(), comp::Box{}), plate_band(plate.display(), comp::Box{});
    comp::Graph g;
    const comp::NodeId root = g.binary(comp::BinaryOp::Over, g.input_band(layer_band, layer->data()),
                                       g.input_band(plate_band, plate.data()));
    std::unique_ptr<comp::BandSink> sink = comp::open_band_sink(out, g.display(root), g.extent(root), wo);
    const comp::StreamStats st = comp::stream(g, root, {{layer.get(), &layer_band}, {&plate_source, &plate_band}}, *sink);
    return st.peak_bytes - plate_source.resident_bytes();  // the plate is held whole by both
}

// Table 3: render + composite, drawn whole against drawn band by band.
int render_and_composite(int reps) {
    const std::string examples = COMP_BENCH_SCENES;
    const GlScene scenes[] = {
        {"floor with a shadow-mapped cube (PCF 3)", examples + "/shadow.json"},
        {"lit transparent cube, drawn twice with culling", examples + "/transparent.json"},
    };
    const std::filesystem::path work = std::filesystem::temp_directory_path() / "comp_raster_bench";
    std::filesystem::create_directories(work);
    const int size = 2048;
    comp::Image plate(comp::Box{0, 0, size, size}, comp::Box{0, 0, size, size}, comp::Init::Uninitialized);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) plate.set(x, y, {float(x) / size, 0.5f, float(y) / size, 1.f});
    comp::WriteOptions wo;
    wo.data_type = "float";
    wo.compression = "none";
    std::printf("| scene, over a plate, %d², 2 threads, float EXR out | drawn whole, then composited: ms (CPU ms) | "
                "drawn band by band into the composite: ms (CPU ms) | whole / banded | held: whole | held: banded | "
                "max difference |\n|---|---:|---:|---:|---:|---:|---:|\n", size);
    for (const GlScene& gs : scenes) {
        Scene s = *load_scene(gs.path);
        s.width = s.height = size;
        RenderRequest req;
        req.threads = 2;
        const RenderPlan plan = comp::raster::plan(s, req);
        const std::string whole_out = (work / "whole.exr").string(), banded_out = (work / "banded.exr").string();
        std::vector<double> ms[2], cpu[2];
        std::size_t held[2] = {0, 0};
        for (int r = 0; r <= reps; ++r)  // the first of each, warming the caches, is not timed
            for (int way = 0; way < 2; ++way) {
                auto t0 = std::chrono::steady_clock::now();
                std::clock_t c0 = std::clock();
                held[way] = way == 0 ? composite_whole(plan, plate, whole_out, wo) : composite_streamed(plan, plate, banded_out, wo);
                if (r == 0) continue;
                cpu[way].push_back(double(std::clock() - c0) * 1000.0 / CLOCKS_PER_SEC);
                ms[way].push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
            }
        const comp::Image whole = comp::read(whole_out), banded = comp::read(banded_out);
        const double diff = whole.data() == banded.data() ? compare(whole, banded).max : INFINITY;
        std::printf("| %s | %.1f (%.1f) | %.1f (%.1f) | %.2f× | %.1f MiB | %.1f MiB | %.1e |\n", gs.label, median(ms[0]),
                    median(cpu[0]), median(ms[1]), median(cpu[1]), median(ms[0]) / median(ms[1]),
                    double(held[0]) / (1 << 20), double(held[1]) / (1 << 20), diff);
        std::fflush(stdout);
    }
    return 0;
}

#ifdef COMP_HAVE_OSMESA

// comp's image against llvmpipe's (row 0 on top), every pixel and channel of the frame.
struct GlError {
    double max = 0, mean = 0, psnr = 0, within = 0;  // within: % of pixels whose channels all differ by <= 1e-4
};

GlError compare_gl(const comp::Image& a, const std::vector<float>& gl) {
    GlError e;
    const comp::Box& d = a.display();
    double sum = 0, sq = 0;
    std::size_t close = 0;
    for (int y = d.y0; y < d.y1; ++y)
        for (int x = d.x0; x < d.x1; ++x) {
            comp::Pixel p = a.at(x, y);
            const float* q = gl.data() + (std::size_t(y - d.y0) * d.width() + (x - d.x0)) * 4;
            double worst = 0;
            for (int c = 0; c < 4; ++c) {
                double diff = std::abs(double(p[c]) - double(q[c]));
                worst = std::max(worst, diff);
                sum += diff;
                sq += diff * diff;
            }
            e.max = std::max(e.max, worst);
            close += worst <= 1e-4;
        }
    double n = double(d.area());
    e.mean = sum / (n * 4);
    e.psnr = sq > 0 ? 10 * std::log10(n * 4 / sq) : 999;
    e.within = 100.0 * double(close) / n;
    return e;
}

// Table 2: comp against llvmpipe, side by side.
// only: scene file stems to run (e.g. fog_floor); empty runs all four.
int versus_gl(int reps, const std::string& plot_data, const std::vector<std::string>& only) {
    const std::string examples = COMP_BENCH_SCENES;
    const std::string bench = examples + "/../../tests/bench/scenes";
    const GlScene scenes[] = {
        {"lit transparent cube, drawn twice with culling", examples + "/transparent.json"},
        {"textured floor, fog, mipmaps", bench + "/fog_floor.json"},
        {"floor with a shadow-mapped cube (PCF 3)", examples + "/shadow.json"},
        {"intersecting transparent objects (OIT / depth peeling)", bench + "/intersecting.json"},
    };
    std::printf("| scene | size | threads | comp ms | llvmpipe ms | comp / llvmpipe | comp CPU ms | llvmpipe CPU ms | "
                "comp / llvmpipe (CPU) | llvmpipe 8-bit ms (CPU) | max err | mean err | PSNR dB | pixels within 1e-4 |\n"
                "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    std::vector<double> ratios, cpu_ratios;
    // One line per row for the time-against-error plot: scene index, scene, size, threads,
    // CPU and wall ratios, mean and max error against llvmpipe.
    std::FILE* plot = plot_data.empty() ? nullptr : std::fopen(plot_data.c_str(), "w");
    if (!plot_data.empty() && !plot) std::fprintf(stderr, "raster_bench: cannot write %s\n", plot_data.c_str());
    int index = 0;
    for (const GlScene& gs : scenes) {
        const std::string stem = std::filesystem::path(gs.path).stem().string();
        if (!only.empty() && std::find(only.begin(), only.end(), stem) == only.end()) {
            ++index;
            continue;
        }
        auto loaded = load_scene(gs.path);
        for (int size : {512, 2048}) {
            Scene s = *loaded;
            s.width = s.height = size;
            for (int threads : {1, 2}) {
                RenderRequest req;
                req.samples = 1;
                req.threads = threads;
                comp::Image img = render(s, req);  // warm-up
                std::vector<double> ms, cpu;
                for (int r = 0; r < reps; ++r) {
                    auto t0 = std::chrono::steady_clock::now();
                    std::clock_t c0 = std::clock();
                    img = render(s, req);
                    cpu.push_back(double(std::clock() - c0) * 1000.0 / CLOCKS_PER_SEC);
                    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
                }
                GlRun gl = render_with_llvmpipe(s, threads, reps);
                if (!gl.error.empty()) {
                    std::printf("| %s | %d² | %d | %.1f | (%s) | | | | | | | | | |\n", gs.label, size, threads, median(ms),
                                gl.error.c_str());
                    continue;
                }
                GlRun gl8 = render_with_llvmpipe(s, threads, reps, true);
                GlError e = compare_gl(img, gl.rgba);
                double ratio = median(ms) / median(gl.ms);
                double cpu_ratio = median(cpu) / median(gl.cpu_ms);
                ratios.push_back(ratio);
                cpu_ratios.push_back(cpu_ratio);
                std::string bytes = gl8.error.empty() ? std::to_string(int(std::lround(median(gl8.ms)))) + " (" +
                                                            std::to_string(int(std::lround(median(gl8.cpu_ms)))) + ")"
                                                      : gl8.error;
                std::printf("| %s | %d² | %d | %.1f | %.1f | %.2f× | %.1f | %.1f | %.2f× | %s | %.2e | %.2e | %.1f | %.2f %% |\n",
                            gs.label, size, threads, median(ms), median(gl.ms), ratio, median(cpu), median(gl.cpu_ms),
                            cpu_ratio, bytes.c_str(), e.max, e.mean, e.psnr, e.within);
                std::fflush(stdout);
                if (plot)
                    std::fprintf(plot, "%d\t%s\t%d\t%d\t%.4f\t%.4f\t%.3e\t%.3e\n", index, gs.label, size, threads,
                                 cpu_ratio, ratio, e.mean, e.max);
            }
        }
        ++index;
    }
    if (plot) std::fclose(plot);
    if (!ratios.empty())
        std::printf("\nMedian comp / llvmpipe over the rows: %.2f× wall, %.2f× CPU\n", median(ratios), median(cpu_ratios));
    return 0;
}
#endif

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> scenes;
    int threads = 0, reps = 5;
    std::string plot_data;
    bool gl = false, composite = false;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::max(1, std::atoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--versus-gl")) gl = true;
        else if (!std::strcmp(argv[i], "--composite")) composite = true;
        else if (!std::strcmp(argv[i], "--plot-data") && i + 1 < argc) plot_data = argv[++i];
        else scenes.push_back(argv[i]);
    }
    if (composite) return render_and_composite(reps);
    if (gl) {
#ifdef COMP_HAVE_OSMESA
        return versus_gl(reps, plot_data, scenes);
#else
        std::fprintf(stderr, "raster_bench: built without OSMesa (libosmesa6-dev); no OpenGL peer\n");
        return 1;
#endif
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
