// Deep merge and flatten, end to end, comp against oiiotool (issue 12's benchmark row):
// two 1920x1080 deep EXRs of ~4 surface samples per pixel each, merged and flattened to a
// float EXR by each tool in a process of its own, under /usr/bin/time for peak memory;
// medians of --reps runs, alternating; the max error of both results against a float64
// reference (every pixel's samples sorted by depth and composited front to back in double).
//
//     deep_bench [--work DIR] [--reps N] [--width W --height H] [--errors-only 1]
// The comp side is deep_merge (deep_merge_main.cpp), beside this program.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include "comp/deep.h"
#include "comp/io.h"

extern char** environ;

namespace {

using comp::Box;
using comp::DeepImage;
using comp::DeepSample;

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// A layer as a renderer's deep output: 0 to 8 surface samples per pixel (mean 4) at random
// depths, premultiplied colour, alpha in (0, 1), sorted by depth (tidy, as renderers write
// them; oiiotool's --deepmerge assumes sorted inputs).
DeepImage make_layer(int w, int h, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> n(0, 8);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    std::vector<std::uint32_t> counts(std::size_t(w) * h);
    for (auto& c : counts) c = std::uint32_t(n(rng));
    DeepImage d(Box{0, 0, w, h}, Box{0, 0, w, h}, counts);
    for (DeepSample& s : d.all_samples()) {
        const float a = 0.05f + 0.9f * u(rng), z = 1 + 99 * u(rng);
        s = {u(rng) * a, u(rng) * a, u(rng) * a, a, z, z};
    }
    return comp::tidy(d);
}

struct Run {
    double seconds = NAN, rss_mb = NAN, cpu_s = NAN;  // wall, peak RSS, user + system
    int status = -1;
};

Run run(const std::vector<std::string>& argv, const std::string& work) {
    const std::string rss = work + "/rss.txt", log = work + "/log.txt";
    std::vector<std::string> full{"/usr/bin/time", "-f", "%M %U %S", "-o", rss};
    full.insert(full.end(), argv.begin(), argv.end());
    std::vector<char*> args;
    for (auto& a : full) args.push_back(a.data());
    args.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    Run r;
    pid_t pid;
    const double t0 = now_s();
    if (posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ) == 0) {
        int status = 0;
        waitpid(pid, &status, 0);
        r.seconds = now_s() - t0;
        r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
        std::ifstream f(rss);
        std::string line, last;
        while (std::getline(f, line))
            if (!line.empty()) last = line;
        double kb = 0, user = 0, sys = 0;
        if (std::sscanf(last.c_str(), "%lf %lf %lf", &kb, &user, &sys) == 3) {
            r.rss_mb = kb / 1024.0;
            r.cpu_s = user + sys;
        }
    }
    posix_spawn_file_actions_destroy(&fa);
    return r;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v.size() % 2 ? v[v.size() / 2] : (v[v.size() / 2 - 1] + v[v.size() / 2]) / 2;
}

// RGBA of an EXR as float, by channel name, whole data window (what both tools wrote).
std::vector<float> read_rgba(const std::string& path, int w, int h) {
    auto in = OIIO::ImageInput::open(path);
    std::vector<float> out(std::size_t(w) * h * 4, NAN);
    if (!in) return out;
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<float> all(std::size_t(spec.width) * spec.height * spec.nchannels);
    in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data());
    const char* names[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) {
        const int k = spec.channelindex(names[c]);
        if (k < 0) continue;
        for (int y = 0; y < spec.height; ++y)
            for (int x = 0; x < spec.width; ++x) {
                const int X = x + spec.x, Y = y + spec.y;
                if (X < 0 || Y < 0 || X >= w || Y >= h) continue;
                out[(std::size_t(Y) * w + X) * 4 + c] = all[(std::size_t(y) * spec.width + x) * spec.nchannels + k];
            }
    }
    return out;
}

// The float64 reference, written out again from OpenEXR's "Interpreting Deep Pixels" (not
// by calling libcomp): both layers' samples of a pixel by depth; samples at the same depth
// (a few pixels of 2 million have them) merged into one (alpha 1 - prod(1 - a_i), colour
// weighted by each one's share of the absorbance -log(1 - a_i)); then front-to-back over.
std::vector<double> reference(const DeepImage& a, const DeepImage& b) {
    std::vector<double> out(a.pixel_count() * 4);
    std::vector<DeepSample> s;
    for (std::size_t p = 0; p < a.pixel_count(); ++p) {
        s.assign(a.samples(p), a.samples(p) + a.count(p));
        s.insert(s.end(), b.samples(p), b.samples(p) + b.count(p));
        std::sort(s.begin(), s.end(), [](const DeepSample& x, const DeepSample& y) { return x.z < y.z; });
        double c[4] = {0, 0, 0, 0};
        for (std::size_t i = 0; i < s.size();) {
            std::size_t j = i;
            double keep = 1, u = 0, m[3] = {0, 0, 0};
            for (; j < s.size() && s[j].z == s[i].z; ++j) {
                const double ai = s[j].a, ui = -std::log1p(-ai);
                keep *= 1 - ai;
                u += ui;
                for (int k = 0; k < 3; ++k) m[k] += (&s[j].r)[k] * (ui / ai);
            }
            const double alpha = 1 - keep, t = 1 - c[3];
            for (int k = 0; k < 3; ++k) c[k] += t * (j - i == 1 ? double((&s[i].r)[k]) : m[k] * alpha / u);
            c[3] += t * (j - i == 1 ? double(s[i].a) : alpha);
            i = j;
        }
        std::copy(c, c + 4, out.begin() + std::ptrdiff_t(p * 4));
    }
    return out;
}

template <class A, class B>
double max_error(const A& x, const B& y) {
    double e = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double d = std::fabs(double(x[i]) - double(y[i]));
        e = std::isnan(d) ? INFINITY : std::max(e, d);
    }
    return e;
}

}  // namespace

int main(int argc, char** argv) {
    std::string work = std::filesystem::temp_directory_path() / "comp-deep-bench";
    int reps = 3, w = 1920, h = 1080;
    bool errors_only = false;  // the files of the last run: only the errors again
    for (int i = 1; i < argc; i += 2) {
        const std::string k = argv[i];
        const bool known = k == "--work" || k == "--reps" || k == "--width" || k == "--height" || k == "--errors-only";
        if (!known || i + 1 >= argc) {
            std::fprintf(stderr, "usage: deep_bench [--reps N] [--width W] [--height H] [--work DIR] [--errors-only 1]\n"
                                 "  comp (the command and the library call) against oiiotool --deepmerge --flatten\n");
            return k == "--help" ? 0 : 2;
        }
        if (k == "--work") work = argv[i + 1];
        else if (k == "--reps") reps = std::stoi(argv[i + 1]);
        else if (k == "--width") w = std::stoi(argv[i + 1]);
        else if (k == "--height") h = std::stoi(argv[i + 1]);
        else errors_only = std::string(argv[i + 1]) == "1";
    }
    std::filesystem::create_directories(work);
    const std::string A = work + "/deep_a.exr", B = work + "/deep_b.exr";
    const std::string oc = work + "/flat_comp.exr", oo = work + "/flat_oiio.exr";
    if (errors_only) {
        const DeepImage a = comp::read_deep(A), b = comp::read_deep(B);
        const std::vector<double> ref = reference(a, b);
        const std::vector<float> fc = read_rgba(oc, w, h), fo = read_rgba(oo, w, h);
        std::printf("error comp vs float64 %.1e, oiiotool vs float64 %.1e, comp vs oiiotool %.1e\n", max_error(fc, ref),
                    max_error(fo, ref), max_error(fc, fo));
        return 0;
    }
    DeepImage a = make_layer(w, h, 1), b = make_layer(w, h, 2);
    comp::write_deep(a, A, "float", "zips");
    comp::write_deep(b, B, "float", "zips");
    const double spp = double(a.sample_count() + b.sample_count()) / (2.0 * w * h);
    const std::string merge = std::filesystem::canonical("/proc/self/exe").parent_path() / "deep_merge";
    const std::string ol = work + "/flat_cli.exr";
    // The comp command is what a user types; deep_merge is the library call
    // (merge_flatten_files) in a program of its own. Both write float ZIPS, oiiotool its
    // default ZIP: the same deflate of the same rows, in chunks of 1 and 16 lines.
    const std::vector<std::string> comp_cmd{COMP_EXE, "-e", "flatten(A over B)", "A=" + A, "B=" + B,
                                            "--data-type", "float", "--compression", "zips", "-o", ol};
    std::vector<Run> cli, lib, peer;
    for (int r = 0; r < reps; ++r) {
        cli.push_back(run(comp_cmd, work));
        lib.push_back(run({merge, A, B, oc}, work));
        peer.push_back(run({"oiiotool", A, B, "--deepmerge", "--flatten", "-d", "float", "-o", oo}, work));
        if (cli.back().status != 0 || lib.back().status != 0 || peer.back().status != 0) {
            std::fprintf(stderr, "deep_bench: a run failed (comp %d, deep_merge %d, oiiotool %d); see %s/log.txt\n",
                         cli.back().status, lib.back().status, peer.back().status, work.c_str());
            return 1;
        }
    }
    const std::vector<double> ref = reference(a, b);
    const std::vector<float> fo = read_rgba(oo, w, h);
    auto med = [](const std::vector<Run>& v, double Run::*field) {
        std::vector<double> x;
        for (const Run& r : v) x.push_back(r.*field);
        return median(x);
    };
    const double To = med(peer, &Run::seconds), Co = med(peer, &Run::cpu_s), Mo = med(peer, &Run::rss_mb);
    std::printf("| workload | comp wall (CPU) | oiiotool wall (CPU) | ratio wall (CPU) | peak memory comp / oiiotool | "
                "error comp vs float64 | oiiotool vs float64 | comp vs oiiotool |\n");
    std::printf("|---|---:|---:|---:|---|---|---|---|\n");
    const std::pair<const char*, const std::vector<Run>*> rows[] = {{"`comp -e 'flatten(A over B)'`", &cli},
                                                                    {"`merge_flatten_files` (library)", &lib}};
    for (const auto& [what, runs] : rows) {
        const std::vector<float> fc = read_rgba(runs == &cli ? ol : oc, w, h);
        const double Tc = med(*runs, &Run::seconds), Cc = med(*runs, &Run::cpu_s), Mc = med(*runs, &Run::rss_mb);
        std::printf("| %s: deep merge + flatten, 2 x %dx%d deep EXR (zips), %.2f samples/px each, median of %d | "
                    "%.2f s (%.2f s) | %.2f s (%.2f s) | %.1fx (%.1fx) | %.0f MB / %.0f MB (%.0f %%) | %.1e | %.1e | %.1e |\n",
                    what, w, h, spp, reps, Tc, Cc, To, Co, To / Tc, Co / Cc, Mc, Mo, 100 * Mc / Mo, max_error(fc, ref),
                    max_error(fo, ref), max_error(fc, fo));
    }
    return 0;
}
