// The C++ side of python_bench.py: the over chain L1 over (L2 over (... over Ln)) through
// comp::Graph, on layers the Python script made and stored as raw float32 RGBA, so both
// sides time the same data in the same run. Prints the median seconds of REPS runs of
// evaluate_into after one warm-up (the output is allocated once, as comp_bench's chain
// does) and writes the result as raw floats.
//
//     graph_chain_bench WIDTH HEIGHT REPS THREADS OUT.raw L1.raw ... Ln.raw
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "comp/graph.h"

namespace {

bool read_raw(const std::string& path, comp::Image& im) {
    std::ifstream in(path, std::ios::binary);
    const auto bytes = std::streamsize(im.pixel_count() * comp::Image::channels * sizeof(float));
    return bool(in.read(reinterpret_cast<char*>(im.pixels()), bytes));
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 8) {
        std::fprintf(stderr, "usage: graph_chain_bench WIDTH HEIGHT REPS THREADS OUT.raw L1.raw L2.raw ...\n");
        return 2;
    }
    const int w = std::stoi(argv[1]), h = std::stoi(argv[2]), reps = std::stoi(argv[3]);
    std::vector<comp::Image> layers;
    for (int i = 6; i < argc; ++i) {
        layers.emplace_back(w, h, comp::Init::Uninitialized);
        if (!read_raw(argv[i], layers.back())) {
            std::fprintf(stderr, "graph_chain_bench: cannot read %s\n", argv[i]);
            return 1;
        }
    }
    comp::Graph g;
    comp::NodeId root = g.input(layers.back());
    for (int k = int(layers.size()) - 2; k >= 0; --k) root = g.binary(comp::BinaryOp::Over, g.input(layers[std::size_t(k)]), root);
    comp::EvalOptions options;
    options.threads = std::stoi(argv[4]);
    comp::Image out(layers[0].display(), g.extent(root), comp::Init::Zero);
    g.evaluate_into(root, out, options);  // warm-up: first touch of the output, thread start
    std::vector<double> seconds;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        g.evaluate_into(root, out, options);
        seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(seconds.begin(), seconds.end());
    std::ofstream(argv[5], std::ios::binary)
        .write(reinterpret_cast<const char*>(out.pixels()), std::streamsize(out.pixel_count() * 4 * sizeof(float)));
    std::printf("%.6f\n", seconds[seconds.size() / 2]);
    return 0;
}
