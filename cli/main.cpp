// comp — the command: bind files to a script's names, evaluate, write the result.
//
//     comp [options] SCRIPT_FILE [NAME=FILE ...]
//     comp [options] -e 'TEXT' [NAME=FILE ...]
//
// Exit status: 0 success; 2 usage or script error (nothing is written); 1 runtime error
// (unreadable input, mismatched windows, a failed write). A failing frame writes nothing,
// and an existing output is left as it was (comp::write renames a finished temporary).
#include <CLI/CLI.hpp>
#include <oneapi/tbb/global_control.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "comp/error.h"
#include "comp/files.h"
#include "comp/expr/reference.h"
#include "comp/expr/script.h"
#include "comp/io.h"
#include "comp/limits.h"
#include "comp/stream.h"

namespace {

namespace expr = comp::expr;

constexpr int exit_runtime = 1;
constexpr int exit_usage = 2;

// A usage error (bad option value, malformed binding): exit 2 with the message.
struct UsageError {
    std::string message;
};

struct Binding {
    std::string name, file;
};

Binding split_binding(const std::string& text, const char* what) {
    auto eq = text.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
        throw UsageError{std::string("expected ") + what + ", got '" + text + "'"};
    return {text.substr(0, eq), text.substr(eq + 1)};
}

// Frame numbers are 0 to 999,999,999 (nine digits: a film at 24 fps for a day runs two
// million frames), and one run processes at most 1,000,000 frames: every frame is checked
// before the first is written, so a typo like 1-1000000000 must fail now, not after
// checking a billion frames. A longer sequence is split into several runs.
constexpr int max_frame_number = 999'999'999;
constexpr int max_frames_per_run = 1'000'000;

struct FrameRange {
    int first = 0, last = 0;
};

int parse_frame_number(const std::string& s, const std::string& text) {
    const bool digits = !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits) throw UsageError{"--frames: expected A-B (e.g. 1-48), got '" + text + "'"};
    long long v = 0;
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || v > max_frame_number)
        throw UsageError{"--frames " + text + ": frame " + s + " is past the last frame number, " +
                         std::to_string(max_frame_number)};
    return int(v);
}

FrameRange parse_frames(const std::string& text) {
    // "A-B" or "N"; frame numbers are non-negative, so the '-' is unambiguous.
    auto dash = text.find('-', 1);
    FrameRange r;
    r.first = parse_frame_number(text.substr(0, dash), text);
    r.last = dash == std::string::npos ? r.first : parse_frame_number(text.substr(dash + 1), text);
    if (r.last < r.first) throw UsageError{"--frames: the range " + text + " runs backwards"};
    if (r.last - r.first >= max_frames_per_run)
        throw UsageError{"--frames " + text + ": " + std::to_string(r.last - r.first + 1) + " frames, more than " +
                         std::to_string(max_frames_per_run) + " in one run (split the range into several runs)"};
    return r;
}

// More threads than any machine comp runs on has; TBB's global_control hangs or crashes
// when asked for tens of thousands.
constexpr int max_threads = 1024;

// CLI11 puts "--threads: " in front of what this returns; "" accepts the value.
std::string check_threads(const std::string& value) {
    const std::string range = "expected 0 to " + std::to_string(max_threads) + " threads (0: all)";
    long long n = 0;
    auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
    if (end != value.data() + value.size() || value.empty() || (ec != std::errc() && ec != std::errc::result_out_of_range))
        return "'" + value + "' is not a number: " + range;
    if (ec != std::errc() || n < 0 || n > max_threads) return value + " is out of range: " + range;
    return {};
}

struct Options {
    std::string script_file, text, output, output_colorspace, data_type, compression, frames;
    std::optional<std::string> memory;  // --memory SIZE
    std::vector<std::string> positional, saves, colorspaces;
    int threads = 0;
    comp::WriteOptions encoding;  // --quality, --subsampling, --png-filter (PNG and JPEG writers)
    bool verbose = false, check = false, list_operators = false, markdown = false, text_given = false;
};

std::string help_footer() {
    return "\nThe language:\n" + expr::language_summary() + "\n" + expr::operator_reference(false) +
           "\nExit status: 0 success, 2 usage or script error, 1 runtime error. See docs/cli.md.\n";
}

// What to run, from the command line alone: the script, its bindings and saves, the frames.
struct Job {
    std::string script_path;  // empty with -e
    std::vector<Binding> bindings, saves;
    bool sequence = false;    // --frames: file names have frame patterns, `frame` is defined
    std::vector<int> frames;  // {0} without --frames
    std::map<std::string, std::string> read_colorspace;  // --colorspace of bound inputs

    std::string at_frame(const std::string& path, int f) const { return sequence ? expr::expand_frame(path, f) : path; }
};

Job parse_job(const Options& o) {
    Job job;
    std::vector<std::string> binding_args = o.positional;
    if (!o.text_given) {
        if (binding_args.empty()) throw UsageError{"no script: give SCRIPT_FILE or -e 'TEXT'"};
        job.script_path = binding_args.front();
        binding_args.erase(binding_args.begin());
    }
    for (const auto& b : binding_args) {
        Binding bd = split_binding(b, "NAME=FILE");
        for (const auto& other : job.bindings)
            if (other.name == bd.name) throw UsageError{"'" + bd.name + "' is bound twice"};
        job.bindings.push_back(bd);
    }
    for (const auto& s : o.saves) job.saves.push_back(split_binding(s, "--save NAME=FILE"));
    job.sequence = !o.frames.empty();
    FrameRange range = job.sequence ? parse_frames(o.frames) : FrameRange{};
    for (int f = range.first; f <= range.last; ++f) job.frames.push_back(f);
    if (!o.check && o.output.empty()) throw UsageError{"no output: give -o FILE (or --check)"};
    if (job.sequence && range.last > range.first) {
        std::vector<std::string> outs{o.output};
        for (const auto& s : job.saves) outs.push_back(s.file);
        for (const auto& path : outs)
            if (!path.empty() && !expr::has_frame_pattern(path))
                throw UsageError{"'" + path + "' has no #### or %04d: every frame would overwrite it"};
    }
    return job;
}

expr::Script compile_script(const Options& o, const Job& job) {
    expr::CompileOptions co;
    for (const auto& b : job.bindings) co.inputs.push_back(b.name);
    for (const auto& s : job.saves) co.saves.push_back(s.name);
    co.frames = job.sequence;
    return o.text_given ? expr::compile(o.text, "-e", co) : expr::compile_file(job.script_path, co);
}

// --colorspace NAME=CS: a bound input (the command reads it so), or a `NAME = load(...)`
// statement (the evaluator reads it so); any other name is a script diagnostic.
void apply_colorspaces(const Options& o, Job& job, expr::Script& script, expr::EvaluateOptions& eo) {
    for (const auto& c : o.colorspaces) {
        Binding cs = split_binding(c, "--colorspace NAME=COLORSPACE");
        bool bound = std::any_of(job.bindings.begin(), job.bindings.end(),
                                 [&](const Binding& b) { return b.name == cs.name; });
        if (bound)
            job.read_colorspace[cs.name] = cs.file;
        else if (script.is_load_statement(cs.name))
            eo.colorspaces[cs.name] = cs.file;
        else
            script.diagnostics.push_back(expr::make_command_line_diagnostic(
                expr::Code::UnknownCommandLineName,
                "--colorspace " + c + ": '" + cs.name + "' is neither a bound input nor a NAME = load(...) statement"));
    }
}

// An input every frame will read: missing or unreadable gets the usual message; there but
// not a regular file (a FIFO, a device, a folder) says what it is, by the rule every reader
// applies (comp/files.h), before anything opens it.
void check_readable(const std::string& path) {
    std::error_code ec;
    if (std::filesystem::exists(path, ec) && !std::filesystem::is_regular_file(path, ec))
        comp::require_regular_file(path, "input");
    if (!std::filesystem::is_regular_file(path, ec) || !std::ifstream(path, std::ios::binary))
        throw comp::IoError(path, "no such readable file");
}

// Nothing is written before every frame is known to be able to run.
void check_before_writing(const Job& job, const expr::Script& script, expr::Evaluator& evaluator) {
    // Every frame's parameters are checked before the first is rendered: a transition whose
    // dissolve leaves [0, 1] at frame 40 fails now, not after 39 frames were written.
    for (int f : job.frames) evaluator.check_frame(f);
    evaluator.check_scenes();
    // Every file any frame will read must be there before the first frame is written: a
    // sequence missing frame 50 of a plate fails now, not half-way.
    for (int f : job.frames) {
        std::vector<std::string> files;
        for (std::size_t i = 0; i < job.bindings.size(); ++i)
            if (script.input_used[i]) files.push_back(job.at_frame(job.bindings[i].file, f));
        for (const auto& p : evaluator.files(f)) files.push_back(p);
        for (const auto& p : files) check_readable(p);
    }
}

// What every frame shares while the frames are written.
struct Session {
    const Options& options;
    const Job& job;
    const std::vector<bool>& used;  // which bindings the script reads (Script::input_used)
    expr::Evaluator& evaluator;
    comp::EvalOptions eval;
    comp::WriteOptions write;
    std::map<std::string, comp::Image> images;  // whole inputs by path: unchanged paths are read once

    // How a bound input is read: its --colorspace override, if any.
    comp::ReadOptions read_options(const std::string& name) const {
        comp::ReadOptions ro;
        if (auto cs = job.read_colorspace.find(name); cs != job.read_colorspace.end()) ro.colorspace = cs->second;
        return ro;
    }
};

// Reads a whole input once for as long as frames keep asking for the same file: `images`
// holds the previous frame's reads, `next` collects this frame's (carried over unchanged).
const comp::Image& read_cached(std::map<std::string, comp::Image>& images, std::map<std::string, comp::Image>& next,
                               const std::string& path, const comp::ReadOptions& ro) {
    const std::string key = path + "\n" + ro.colorspace;
    if (auto it = next.find(key); it != next.end()) return it->second;
    if (auto it = images.find(key); it != images.end()) return next.emplace(key, std::move(it->second)).first->second;
    return next.emplace(key, comp::read(path, ro)).first->second;
}

double ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

// A frame evaluated whole: every input read into memory, then the saves and the result
// written (the path for --save, which needs intermediates as images).
void whole_frame(Session& s, int f, const std::string& out_path) {
    const Job& job = s.job;
    auto start = std::chrono::steady_clock::now();
    expr::Inputs inputs;
    std::map<std::string, comp::Image> next;
    for (std::size_t i = 0; i < job.bindings.size(); ++i)
        if (s.used[i])
            inputs[job.bindings[i].name] = &read_cached(s.images, next, job.at_frame(job.bindings[i].file, f),
                                                        s.read_options(job.bindings[i].name));
    s.images = std::move(next);
    auto read_done = std::chrono::steady_clock::now();
    expr::Evaluation result = s.evaluator.run(inputs, f);
    auto eval_done = std::chrono::steady_clock::now();
    // Everything is evaluated: now write, saves first, the output last.
    for (const auto& save : job.saves) comp::write(result.saved.at(save.name), job.at_frame(save.file, f), s.write);
    comp::write(result.result, out_path, s.write);
    auto done = std::chrono::steady_clock::now();
    if (s.options.verbose) {
        if (job.sequence) std::cerr << "frame " << f << ":\n";
        std::cerr << result.description << result.program;
        std::cerr << "result: display " << comp::to_string(result.result.display()) << ", data "
                  << comp::to_string(result.result.data()) << "\n";
        std::fprintf(stderr, "time: read %.1f ms, render/load %.1f ms, evaluate %.1f ms, write %.1f ms -> %s\n",
                     ms(start, read_done), result.prepare_ms, result.composite_ms, ms(eval_done, done), out_path.c_str());
    }
}

// Peak resident memory of this process so far, in MiB.
double peak_rss_mib() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0;
}

// The inputs of one streamed frame: band buffers refilled by their sources, and the whole
// images of inputs that stay the same across a sequence.
struct StreamedInputs {
    std::vector<std::unique_ptr<comp::BandSource>> sources;
    std::vector<comp::Image> bands;  // parallel to sources; the Graph keeps pointers to these
    expr::BandExtents extents;
    expr::Inputs inputs;
};

StreamedInputs open_inputs(Session& s, int f) {
    const Job& job = s.job;
    StreamedInputs in;
    in.bands.reserve(job.bindings.size());
    std::map<std::string, comp::Image> next;
    for (std::size_t i = 0; i < job.bindings.size(); ++i) {
        if (!s.used[i]) continue;
        const Binding& b = job.bindings[i];
        const std::string path = job.at_frame(b.file, f);
        const comp::ReadOptions ro = s.read_options(b.name);
        if (job.sequence && job.frames.size() > 1 && !expr::has_frame_pattern(b.file)) {
            in.inputs[b.name] = &read_cached(s.images, next, path, ro);
            continue;
        }
        in.sources.push_back(comp::open_band_source(path, ro));
        in.bands.emplace_back(in.sources.back()->display(), comp::Box{});
        in.extents[b.name] = in.sources.back()->data();
        in.inputs[b.name] = &in.bands.back();
    }
    s.images = std::move(next);
    return in;
}

// A frame evaluated band by band (comp::stream): inputs are read a band of rows at a time
// (EXR; other formats are decoded whole by their source) and the output written a band at a
// time, so peak memory is a few bands per input, not whole images. In a sequence, inputs
// without a frame pattern stay the same and are read once, whole.
void stream_frame(Session& s, int f, const std::string& out_path) {
    auto start = std::chrono::steady_clock::now();
    StreamedInputs in = open_inputs(s, f);
    std::vector<comp::StreamInput> streamed;
    for (std::size_t j = 0; j < in.sources.size(); ++j) streamed.push_back({in.sources[j].get(), &in.bands[j]});
    auto opened = std::chrono::steady_clock::now();

    expr::Lowered low = s.evaluator.lower(in.inputs, f, in.extents);  // renders what the script needs
    auto lowered = std::chrono::steady_clock::now();
    const comp::Box data = low.graph.extent(low.result);
    std::unique_ptr<comp::BandSink> sink = comp::open_band_sink(out_path, low.graph.display(), data, s.write);
    const comp::StreamStats st = comp::stream(low.graph, low.result, streamed, *sink, s.eval);
    if (s.options.verbose) {
        if (s.job.sequence) std::cerr << "frame " << f << ":\n";
        std::cerr << low.description;
        // The program each band ran (the last, shorter band compiles the same steps).
        const comp::Box band{data.x0, data.y0, data.x1, std::min(data.y1, data.y0 + st.band_rows)};
        if (st.bands > 0) std::cerr << low.graph.describe_program(low.result, band, s.eval);
        std::cerr << "result: display " << comp::to_string(low.graph.display()) << ", data " << comp::to_string(data)
                  << "\n";
        std::fprintf(stderr,
                     "streamed: %d bands of %d rows; band buffers and decoders %.1f MiB; peak resident %.1f MiB\n",
                     st.bands, st.band_rows, double(st.peak_bytes) / (1 << 20), peak_rss_mib());
        std::fprintf(stderr,
                     "time: open %.1f ms, render/load %.1f ms, read %.1f ms, evaluate %.1f ms, write %.1f ms -> %s\n",
                     ms(start, opened), ms(opened, lowered), st.read_seconds * 1e3, st.eval_seconds * 1e3,
                     st.write_seconds * 1e3, out_path.c_str());
    }
}

void write_frames(Session& s) {
    const std::vector<int>& frames = s.job.frames;
    bool progress = s.job.sequence && frames.size() > 1 && isatty(2) && !s.options.verbose;
    for (std::size_t k = 0; k < frames.size(); ++k) {
        int f = frames[k];
        std::string out_path = s.job.at_frame(s.options.output, f);
        if (s.job.saves.empty())
            stream_frame(s, f, out_path);
        else
            whole_frame(s, f, out_path);
        if (progress) {
            std::fprintf(stderr, "\rcomp: frame %d (%zu/%zu)", f, k + 1, frames.size());
            if (k + 1 == frames.size()) std::fputc('\n', stderr);
        }
    }
}

// --memory SIZE replaces COMP_MEMORY and the default budget (comp/limits.h) for the run.
void apply_memory_budget(const Options& o) {
    if (!o.memory) return;
    try {
        comp::set_memory_budget(comp::parse_memory_size(*o.memory));
    } catch (const comp::Error& e) {
        throw UsageError{std::string("--memory: ") + e.what()};
    }
}

int run(const Options& o) {
    apply_memory_budget(o);
    Job job = parse_job(o);
    expr::Script script = compile_script(o, job);
    expr::EvaluateOptions eo;
    apply_colorspaces(o, job, script, eo);
    std::cerr << script.format_diagnostics();
    if (!script.ok()) return exit_usage;

    eo.eval.threads = o.threads;
    eo.render_threads = o.threads;
    expr::Evaluator evaluator(script, eo);
    check_before_writing(job, script, evaluator);
    if (o.check) {
        if (o.verbose) std::cerr << "comp: " << (o.text_given ? "-e" : job.script_path) << " is valid\n";
        return 0;
    }
    comp::WriteOptions wo = o.encoding;
    wo.colorspace = o.output_colorspace;
    wo.data_type = o.data_type;
    wo.compression = o.compression;
    Session session{o, job, script.input_used, evaluator, eo.eval, wo, {}};
    write_frames(session);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    comp::install_signal_cleanup();  // no .tmp file left behind by Ctrl-C, kill or a closed terminal
    Options o;
    CLI::App app{"comp: composite images with Porter-Duff expressions.\n\n"
                 "  comp [options] SCRIPT_FILE [NAME=FILE ...]\n"
                 "  comp [options] -e 'TEXT' [NAME=FILE ...]\n",
                 "comp"};
    app.footer(help_footer());
    app.add_option("args", o.positional, "the script file (unless -e), then NAME=FILE bindings");
    auto* text = app.add_option("-e,--expression", o.text, "the script text itself instead of a file");
    app.add_option("-o,--output", o.output, "write the result here (required unless --check)");
    app.add_option("--save", o.saves, "also write the named intermediate value (repeatable)")->type_name("NAME=FILE");
    app.add_option("--colorspace", o.colorspaces, "read input NAME as colour space CS (repeatable)")
        ->type_name("NAME=CS");
    app.add_option("--output-colorspace", o.output_colorspace, "colour space of the written files");
    app.add_option("--data-type", o.data_type, "pixel type of the written files")
        ->check(CLI::IsMember({"half", "float", "uint8", "uint16"}));
    app.add_option("--compression", o.compression, "compression of the written files (e.g. zip, piz, none; PNG: zip:0-9, default zip:2)");
    app.add_option("--quality", o.encoding.quality, "JPEG quality, 1-100 (default 95)")->check(CLI::Range(1, 100));
    app.add_option("--subsampling", o.encoding.subsampling, "JPEG chroma subsampling (default 420)")
        ->check(CLI::IsMember({"444", "422", "420"}));
    app.add_option("--png-filter", o.encoding.png_filter, "PNG row filter (default up; with --compression zip:N)")
        ->check(CLI::IsMember({"none", "sub", "up", "avg", "paeth", "all"}));
    app.add_option("--threads", o.threads, "threads to use, at most 1024; 0: all")
        ->check(CLI::Validator(check_threads, "0..1024"));
    app.add_option("--memory", o.memory, "the most memory one input may make comp allocate (e.g. 4G, 512M)")
        ->type_name("SIZE");
    app.add_option("--frames", o.frames, "process frames A to B: #### or %04d in file names, `frame` in scripts")
        ->type_name("A-B");
    app.add_flag("-v,--verbose", o.verbose, "print the DAG, the compiled program, extents and times on stderr");
    app.add_flag("--check", o.check, "parse and validate (inputs exist and are readable) without rendering");
    app.add_flag("--list-operators", o.list_operators, "print every operator with its formula and extent");
    app.add_flag("--markdown", o.markdown, "with --list-operators: as Markdown tables");
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return exit_usage;
    }
    if (o.list_operators) {
        std::cout << comp::expr::operator_reference(o.markdown);
        return 0;
    }
    o.text_given = text->count() > 0;
    if (!o.text_given && o.positional.empty()) {
        std::cerr << app.help();
        return exit_usage;
    }
    std::optional<tbb::global_control> limit;
    if (o.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, std::size_t(o.threads));
    try {
        return run(o);
    } catch (const UsageError& e) {
        std::cerr << "comp: " << e.message << "\n";
        return exit_usage;
    } catch (const comp::expr::ScriptError& e) {
        std::cerr << e.what();
        return exit_usage;
    } catch (const comp::Error& e) {
        std::cerr << "comp: " << e.what() << "\n";
        return exit_runtime;
    } catch (const std::exception& e) {
        std::cerr << "comp: " << e.what() << "\n";
        return exit_runtime;
    }
}
