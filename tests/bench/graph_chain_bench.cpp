// The C++ side of python_bench.py: the over chain L1 over (L2 over (... over Ln)) through
// comp::Graph, on layers the Python script made and stored as raw float32 RGBA, so both
// sides time the same data in the same run. MODE says where the result goes, as the Python
// rows do: `into` evaluates into one output allocated and touched once before the timing
// (evaluate_into, as comp_bench's chain does), `new` makes a new Image each time (evaluate:
// allocation and first touch of 128 MB included). Prints the median wall seconds and the
// median CPU seconds (all threads, user + system) of REPS runs after one warm-up, and
// writes the last result as raw floats.
//
//     graph_chain_bench WIDTH HEIGHT REPS THREADS MODE OUT.raw L1.raw ... Ln.raw
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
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

double cpu_seconds() {
    timespec t{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
    const std::string mode = argc > 5 ? argv[5] : "";
    if (argc < 9 || (mode != "into" && mode != "new")) {
        std::fprintf(stderr, "usage: graph_chain_bench WIDTH HEIGHT REPS THREADS into|new OUT.raw L1.raw L2.raw ...\n");
        return 2;
    }
    const int w = std::stoi(argv[1]), h = std::stoi(argv[2]), reps = std::stoi(argv[3]);
    std::vector<comp::Image> layers;
    for (int i = 7; i < argc; ++i) {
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
    auto run = [&] {
        if (mode == "into")
            g.evaluate_into(root, out, options);
        else
            out = g.evaluate(root, options);  // the previous result is freed after, as in Python
    };
    run();  // warm-up: first touch of the output, thread start
    std::vector<double> wall, cpu;
    for (int r = 0; r < reps; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cpu_seconds();
        run();
        cpu.push_back(cpu_seconds() - c0);
        wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::ofstream(argv[6], std::ios::binary)
        .write(reinterpret_cast<const char*>(out.pixels()), std::streamsize(out.pixel_count() * 4 * sizeof(float)));
    std::printf("%.6f %.6f\n", median(wall), median(cpu));
    return 0;
}
