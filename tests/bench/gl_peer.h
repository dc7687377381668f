// The rasterizer bench's peer: the same scene drawn by Mesa's llvmpipe (an LLVM-JIT-compiled
// software OpenGL) through OSMesa, for raster_bench's comp-vs-OpenGL table. A benchmark
// peer only: libcomp never links it.
//
// The scene model (raster/scene.h) is translated into GL calls that draw what comp draws:
// comp's lighting formula per fragment (GLSL 1.20, a local viewer, every light type),
// texture environment `modulate` on comp's own mipmap levels, fog by eye distance, shadow
// maps rendered with glPolygonOffset into a 24-bit depth texture and compared like comp's
// PCF, premultiplied over in comp's drawing order (closed transparent objects far faces
// first), and for order-independent scenes depth peeling composited front to back with
// glBlendFunc(GL_ONE_MINUS_DST_ALPHA, GL_ONE). The colour buffer is float RGBA, so nothing is
// clamped or quantized, as in comp (or, asked for, 8-bit RGBA: llvmpipe's fastest path,
// timed only). One sample per pixel (plain aliased GL).
#pragma once

#include <string>
#include <vector>

namespace comp::raster {
class Scene;
}

struct GlRun {
    std::string error;          // empty when it worked
    std::vector<float> rgba;    // premultiplied RGBA, row 0 at the top (comp's order); float buffers only
    std::vector<double> ms;     // wall time of each timed draw, including glFinish
    std::vector<double> cpu_ms; // the process's CPU time (all threads) of each
};

// Draws `scene` reps + 1 times (the first, which compiles the shaders, is not timed) with
// llvmpipe on `threads` threads: 1 runs everything in the calling thread (LP_NUM_THREADS=0),
// n > 1 gives llvmpipe n rasterizer threads. llvmpipe reads its thread count once per
// process, so each call runs in a child process (fork).
// byte_buffer: an 8-bit RGBA colour buffer instead of float.
GlRun render_with_llvmpipe(const comp::raster::Scene& scene, int threads, int reps, bool byte_buffer = false);
