// comp — the command: bind files to a script's names, evaluate, write the result.
//
//     comp [options] SCRIPT_FILE [NAME=FILE ...]
//     comp [options] -e 'TEXT' [NAME=FILE ...]
//
// Exit status: 0 success; 2 usage or script error, a bad option value among them (nothing is
// written); 1 runtime error (unreadable input, mismatched windows, a failed write). A failing frame writes nothing,
// and an existing output is left as it was (comp::write renames a finished temporary).
#include <CLI/CLI.hpp>
#include <oneapi/tbb/global_control.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "comp/deep.h"
#include "comp/error.h"
#include "comp/files.h"
#include "comp/expr/reference.h"
#include "comp/expr/script.h"
#include "comp/io.h"
#include "comp/limits.h"
#include "comp/pass_through.h"
#include "comp/stream.h"
#include "losses.h"
#include "options.h"
#include "std_streams.h"
#include "frames.h"
#include "sequence.h"
#include "usage.h"

namespace {

namespace expr = comp::expr;

using comp::cli::exit_runtime;
using comp::cli::exit_usage;
using comp::cli::UsageError;

struct Binding {
    std::string name, file;
};

Binding split_binding(const std::string& text, const char* what) {
    auto eq = text.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
        throw UsageError{std::string("expected ") + what + ", got '" + text + "'"};
    return {text.substr(0, eq), text.substr(eq + 1)};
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
    std::vector<std::string> positional, saves, colorspaces, layers, parts;
    int threads = 0;
    bool strict = false, rgba = false, float64 = false;
    comp::WriteOptions encoding;  // --quality, --subsampling, --png-filter (PNG and JPEG writers)
    bool verbose = false, check = false, list_operators = false, markdown = false, text_given = false;
    // Sequences (cli/frames.h, cli/sequence.h, docs/farm.md)
    std::string task;         // --task I/N
    int chunk = 0;            // --chunk K
    int parallel_frames = 0;  // --parallel-frames N
    bool skip_missing = false, resume = false;
};

// What to run, from the command line alone: the script, its bindings and saves, the frames.
struct Job {
    std::string script_path;  // empty with -e
    std::vector<Binding> bindings, saves;
    bool sequence = false;    // --frames: file names have frame patterns, `frame` is defined
    std::vector<int> frames;  // {0} without --frames
    std::map<std::string, std::string> read_colorspace;  // --colorspace of bound inputs
    std::map<std::string, std::string> read_layer, read_part;  // --layer, --part of bound inputs

    std::string at_frame(const std::string& path, int f) const { return sequence ? expr::expand_frame(path, f) : path; }
};

// Without --frames a file name is used as written, #### and all; say so, since the user
// most likely meant a sequence (oiiotool treats such a name the same way).
void hint_frame_patterns(const Job& job, const std::vector<std::string>& outputs) {
    std::vector<std::string> paths = outputs;
    for (const auto& b : job.bindings) paths.push_back(b.file);
    for (const auto& path : paths)
        if (!path.empty() && expr::has_frame_pattern(path))
            std::cerr << "comp: hint: '" << path << "' has a frame pattern (#### or %04d) but no --frames was given, "
                      << "so it is the file's name as written; give --frames (e.g. --frames 1-48) for a sequence\n";
}

// --task I/N [--chunk K]: this task's share of the frames (cli/frames.h).
void take_task_share(const Options& o, Job& job) {
    if (o.task.empty()) {
        if (o.chunk > 0) throw UsageError{"--chunk: only with --task I/N (the frames a task takes at a time)"};
        return;
    }
    if (!job.sequence) throw UsageError{"--task " + o.task + ": only with --frames (the frames the tasks share)"};
    comp::cli::Task task = comp::cli::parse_task(o.task);
    task.chunk = o.chunk;
    const std::size_t all = job.frames.size();
    job.frames = comp::cli::task_frames(job.frames, task);
    if (job.frames.empty())
        std::cerr << "comp: --task " << o.task << ": no frames for this task (the " << all
                  << " frames make fewer chunks than tasks)\n";
}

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
    job.frames = job.sequence ? comp::cli::parse_frame_list(o.frames) : std::vector<int>{0};
    if (!o.check && o.output.empty()) throw UsageError{"no output: give -o FILE (or --check)"};
    std::vector<std::string> outs{o.output};
    for (const auto& s : job.saves) outs.push_back(s.file);
    // Checked on the whole list, before --task takes its share: tasks of one array that
    // each wrote one frame to the same name would overwrite each other.
    if (job.sequence && job.frames.size() > 1)
        for (const auto& path : outs)
            if (!path.empty() && !expr::has_frame_pattern(path))
                throw UsageError{"'" + path + "' has no #### or %04d: every frame would overwrite it"};
    if (!job.sequence) hint_frame_patterns(job, outs);
    take_task_share(o, job);
    return job;
}

expr::Script compile_script(const Options& o, const Job& job) {
    expr::CompileOptions co;
    for (const auto& b : job.bindings) co.inputs.push_back(b.name);
    for (const auto& s : job.saves) co.saves.push_back(s.name);
    co.frames = job.sequence;
    // A binding to a deep EXR is a deep value (docs/deep.md), as its first frame's file is.
    co.first_frame = job.frames.empty() ? 0 : job.frames.front();
    for (const auto& b : job.bindings)
        if (comp::is_deep_exr(job.at_frame(b.file, co.first_frame))) co.deep_inputs.push_back(b.name);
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

// --layer NAME=LAYER and --part NAME=PART choose what a bound input's file means (a
// load() says the same with layer= and part=); any other name is a script diagnostic.
void apply_input_choices(const Options& o, Job& job, expr::Script& script) {
    auto apply = [&](const std::vector<std::string>& args, const char* option, std::map<std::string, std::string>& to) {
        for (const auto& c : args) {
            Binding b = split_binding(c, (std::string(option) + " NAME=VALUE").c_str());
            bool bound = std::any_of(job.bindings.begin(), job.bindings.end(),
                                     [&](const Binding& x) { return x.name == b.name; });
            if (bound) {
                to[b.name] = b.file;
                continue;
            }
            script.diagnostics.push_back(expr::make_command_line_diagnostic(
                expr::Code::UnknownCommandLineName, std::string(option) + " " + c + ": '" + b.name +
                                                        "' is not a bound input (for load(), write " +
                                                        (option + 2) + "=\"...\")"));
        }
    };
    apply(o.layers, "--layer", job.read_layer);
    apply(o.parts, "--part", job.read_part);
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

// The files frame f reads: the bound inputs the script uses, its load() and render() files.
std::vector<std::string> frame_inputs(const Job& job, const expr::Script& script, const expr::Evaluator& evaluator,
                                      int f) {
    std::vector<std::string> files;
    for (std::size_t i = 0; i < job.bindings.size(); ++i)
        if (script.input_used[i]) files.push_back(job.at_frame(job.bindings[i].file, f));
    for (const auto& p : evaluator.files(f)) files.push_back(p);
    return files;
}

// Nothing is written before every frame is known to be able to run. Returns the frames
// that --skip-missing leaves out (and takes out of job.frames); without it, a missing
// input fails the run, every missing file listed.
std::vector<int> check_before_writing(const Options& o, Job& job, const expr::Script& script,
                                      expr::Evaluator& evaluator) {
    // Every frame's parameters are checked before the first is rendered: a transition whose
    // dissolve leaves [0, 1] at frame 40 fails now, not after 39 frames were written.
    for (int f : job.frames) evaluator.check_frame(f);
    evaluator.check_scenes();
    // Every file any frame will read must be there before the first frame is written: a
    // sequence missing frame 50 of a plate fails now, not half-way.
    std::vector<int> missing = comp::cli::frames_missing_inputs(
        job.frames, [&](int f) { return frame_inputs(job, script, evaluator, f); }, check_readable);
    if (missing.empty()) return missing;
    if (!job.sequence) throw comp::cli::Reported{exit_runtime};
    const std::string which = "frames " + comp::cli::format_frame_list(missing) + " (" +
                              std::to_string(missing.size()) + " of " + std::to_string(job.frames.size()) + ")";
    if (!o.skip_missing) {
        std::cerr << "comp: " << which << " miss inputs; nothing was written (--skip-missing writes the others)\n";
        throw comp::cli::Reported{exit_runtime};
    }
    std::cerr << "comp: --skip-missing: " << which << " miss inputs and are not written\n";
    const std::set<int> skip(missing.begin(), missing.end());
    job.frames.erase(std::remove_if(job.frames.begin(), job.frames.end(), [&](int f) { return skip.count(f) > 0; }),
                     job.frames.end());
    return missing;
}

// --resume: frames whose outputs are all there, complete and newer than their inputs and
// the script are not written again (a failed farm job resubmitted as is redoes the rest).
void skip_written_frames(const Options& o, Job& job, const expr::Script& script, const expr::Evaluator& evaluator) {
    if (!o.resume) return;
    std::vector<int> todo, done;
    for (int f : job.frames) {
        std::vector<std::string> outputs{job.at_frame(o.output, f)};
        for (const auto& save : job.saves) outputs.push_back(job.at_frame(save.file, f));
        std::vector<std::string> inputs = frame_inputs(job, script, evaluator, f);
        if (!job.script_path.empty()) inputs.push_back(job.script_path);
        (comp::cli::outputs_up_to_date(outputs, inputs) ? done : todo).push_back(f);
    }
    if (!done.empty())
        std::cerr << "comp: --resume: frames " << comp::cli::format_frame_list(done) << " (" << done.size() << " of "
                  << job.frames.size() << ") are written and up to date, and are skipped\n";
    job.frames = todo;
}

// A whole input kept across frames, with what reading it found.
struct CachedInput {
    comp::Image image;
    comp::ReadReport report;
};

// What every frame shares while the frames are written.
struct Session {
    const Options& options;
    const Job& job;
    const std::vector<bool>& used;  // which bindings the script reads (Script::input_used)
    expr::Evaluator& evaluator;
    comp::EvalOptions eval;
    comp::WriteOptions write;
    std::map<std::string, CachedInput> images;  // whole inputs by path: unchanged paths are read once
    bool whole = false;  // read inputs whole, not band by band: a reformat() scales (Script::scales)
    // or a value is deep or computed by the depth library (Script::uses_depth) in a way that
    // cannot be streamed (Script::deep_streams)
    std::vector<std::string> deep_inputs;  // bindings to deep EXRs (CompileOptions::deep_inputs)

    // How a bound input is read: its --colorspace, --layer and --part, if any.
    comp::ReadOptions read_options(const std::string& name) const {
        comp::ReadOptions ro;
        auto given = [&](const std::map<std::string, std::string>& m) {
            auto it = m.find(name);
            return it == m.end() ? std::string() : it->second;
        };
        ro.colorspace = given(job.read_colorspace);
        ro.layer = given(job.read_layer);
        ro.part = given(job.read_part);
        return ro;
    }

    // The options of an output whose frame read `read` (its defaults follow them) and whose
    // value passes through `kept` (comp/pass_through.h): that input's metadata and other
    // channels are written.
    comp::WriteOptions write_options(const std::vector<comp::cli::ReadInput>& read, const comp::PassThrough& kept) const {
        std::vector<comp::ReadReport> reports;
        comp::WriteOptions wo = write;
        for (const auto& r : read) {
            reports.push_back(r.report);
            if (!kept.input || r.image != kept.input) continue;
            wo.metadata = r.report.metadata;
            wo.other_channels = comp::placed_channels(kept, r.image, r.report.other_channels);
        }
        comp::follow_inputs(wo, reports);
        return wo;
    }
};

// Reads a whole input once for as long as frames keep asking for the same file: `images`
// holds the previous frame's reads, `next` collects this frame's (carried over unchanged).
const CachedInput& read_cached(std::map<std::string, CachedInput>& images, std::map<std::string, CachedInput>& next,
                               const std::string& path, const comp::ReadOptions& ro) {
    const std::string key = path + "\n" + ro.colorspace + "\n" + ro.layer + "\n" + ro.part;
    if (auto it = next.find(key); it != next.end()) return it->second;
    if (auto it = images.find(key); it != images.end()) return next.emplace(key, std::move(it->second)).first->second;
    CachedInput in;
    in.image = comp::read(path, ro, in.report);
    return next.emplace(key, std::move(in)).first->second;
}

// The reads of a frame that load() and render() did, named for messages.
void add_script_reads(std::vector<comp::cli::ReadInput>& read, const std::vector<comp::ReadReport>& reports) {
    for (const auto& r : reports) read.push_back({"a load() or render()", "", r, nullptr});
}

// printf into a string (the -v lines of a frame are written in one piece).
template <class... Args>
std::string printed(const char* format, Args... args) {
    char line[1024];
    std::snprintf(line, sizeof line, format, args...);
    return line;
}

std::size_t image_bytes(const comp::Image& im) { return im.pixel_count() * (16 + (im.has_depth() ? 4 : 0)); }

double ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

// A deep result is written as a deep scanline EXR (comp::write_deep: half colour by
// default, float Z); any other output name is the user's option error, found before rendering.
void check_deep_output(const std::string& path, const std::string& what) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext != ".exr")
        throw comp::OptionError(path, what + " is written as a deep EXR: name the file .exr, or flatten(...) the value");
}

const char* const deep_result_text = "the script's result is a deep image, which";

// `what`: the value, for the error when `path` is not an EXR.
void write_deep_value(const comp::DeepImage& d, const std::string& path, const comp::WriteOptions& wo,
                      const std::string& what) {
    check_deep_output(path, what);
    comp::write_deep(d, path, wo.data_type, wo.compression);
}

// A frame evaluated whole: every input read into memory, then the saves and the result
// written (the path for --save, which needs intermediates as images, and for a scaling
// reformat(), which filters its operand's neighbouring pixels).
std::size_t whole_frame(Session& s, int f, const std::string& out_path) {
    const Job& job = s.job;
    auto start = std::chrono::steady_clock::now();
    expr::Inputs inputs;
    expr::DeepInputs deep_inputs;
    std::vector<comp::DeepImage> deep_images;
    deep_images.reserve(job.bindings.size());
    std::vector<comp::cli::ReadInput> read;
    std::map<std::string, CachedInput> next;
    for (std::size_t i = 0; i < job.bindings.size(); ++i)
        if (s.used[i]) {
            const std::string path = job.at_frame(job.bindings[i].file, f);
            const std::string& name = job.bindings[i].name;
            if (std::find(s.deep_inputs.begin(), s.deep_inputs.end(), name) != s.deep_inputs.end()) {
                comp::ReadReport report;  // NaN/Inf counted as for flat inputs (said below, refused by --strict)
                deep_inputs[name] = &deep_images.emplace_back(comp::read_deep(path, report));
                read.push_back({name, path, report, nullptr});
                continue;
            }
            const CachedInput& in = read_cached(s.images, next, path, s.read_options(job.bindings[i].name));
            inputs[job.bindings[i].name] = &in.image;
            read.push_back({job.bindings[i].name, path, in.report, &in.image});
        }
    s.images = std::move(next);
    auto read_done = std::chrono::steady_clock::now();
    expr::Evaluation result = s.evaluator.run(inputs, f, deep_inputs);
    auto eval_done = std::chrono::steady_clock::now();
    add_script_reads(read, result.reads);
    std::cerr << comp::cli::input_notes(read, s.options.verbose);
    if (s.options.strict) comp::cli::refuse_nonfinite(read);
    // Everything is evaluated: now write, saves first, the output last.
    for (const auto& save : job.saves) {
        comp::WriteReport report;
        const std::string path = job.at_frame(save.file, f);
        if (auto d = result.saved_deep.find(save.name); d != result.saved_deep.end()) {
            write_deep_value(d->second, path, s.write, "--save " + save.name + ": a deep image");
            continue;
        }
        comp::write(result.saved.at(save.name), path, s.write_options(read, result.kept_from[save.name]), report);
        std::cerr << comp::cli::output_note(path, report);
        if (s.options.verbose) comp::cli::write_log(comp::cli::kept_note(path, report));
    }
    comp::WriteReport report;
    if (result.deep)
        write_deep_value(*result.deep, out_path, s.write, deep_result_text);
    else
        comp::write(result.result, out_path, s.write_options(read, result.kept_from[""]), report);
    std::cerr << comp::cli::output_note(out_path, report);
    auto done = std::chrono::steady_clock::now();
    if (s.options.verbose) {
        std::ostringstream log;
        if (job.sequence) log << "frame " << f << ":\n";
        log << result.description << result.program << comp::cli::kept_note(out_path, report);
        log << "result: display " << comp::to_string(result.result.display()) << ", data "
            << comp::to_string(result.result.data()) << "\n";
        log << printed("time: read %.1f ms, render/load %.1f ms, evaluate %.1f ms, write %.1f ms -> %s\n",
                       ms(start, read_done), result.prepare_ms, result.composite_ms, ms(eval_done, done),
                       out_path.c_str());
        comp::cli::write_log(log.str());
    }
    // What the frame held: its inputs, the result and the saved values (the renders and
    // loads of this path are not counted).
    std::size_t bytes = image_bytes(result.result);
    for (const auto& [name, image] : result.saved) bytes += image_bytes(image);
    for (const auto& [name, image] : inputs) bytes += image_bytes(*image);
    return bytes;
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
    std::vector<comp::cli::ReadInput> streamed;  // parallel to sources; reports filled by reads()
    std::vector<comp::cli::ReadInput> whole;     // inputs read whole (kept across frames)

    // Every input's report as it stands (a streamed input counts NaN/Inf band by band).
    std::vector<comp::cli::ReadInput> reads() const {
        std::vector<comp::cli::ReadInput> out = whole;
        for (std::size_t j = 0; j < sources.size(); ++j)
            out.push_back({streamed[j].name, streamed[j].path, sources[j]->report(), &bands[j]});
        return out;
    }
    expr::BandExtents extents;
    expr::Inputs inputs;
    expr::DeepFiles deep_files;  // deep bindings: the Lowered's streamed values read them
};

// Each deep file a streamed value read, with its report as it stands (NaN/Inf so far).
// `inputs[k]` names the binding of bands.files()[k]; `image` is what the Graph reads them as.
void add_deep_reads(std::vector<comp::cli::ReadInput>& read, const comp::DeepBands& bands,
                    const std::vector<std::string>& inputs, const comp::Image* image) {
    const std::vector<const comp::DeepReader*> files = bands.files();
    for (std::size_t k = 0; k < files.size(); ++k)
        read.push_back({inputs.at(k), files[k]->path(), files[k]->report(), image});
}

void add_deep_reads(std::vector<comp::cli::ReadInput>& read, const expr::Lowered& low) {
    for (const expr::StreamedValue& v : low.streamed)
        if (v.deep) add_deep_reads(read, *v.deep, v.inputs, v.band.get());
}

StreamedInputs open_inputs(Session& s, int f) {
    const Job& job = s.job;
    StreamedInputs in;
    in.bands.reserve(job.bindings.size());
    std::map<std::string, CachedInput> next;
    for (std::size_t i = 0; i < job.bindings.size(); ++i) {
        if (!s.used[i]) continue;
        const Binding& b = job.bindings[i];
        const std::string path = job.at_frame(b.file, f);
        const comp::ReadOptions ro = s.read_options(b.name);
        if (std::find(s.deep_inputs.begin(), s.deep_inputs.end(), b.name) != s.deep_inputs.end()) {
            in.deep_files[b.name] = path;  // read band by band by the flatten() that names it
            continue;
        }
        if (job.sequence && job.frames.size() > 1 && !expr::has_frame_pattern(b.file)) {
            const CachedInput& cached = read_cached(s.images, next, path, ro);
            in.inputs[b.name] = &cached.image;
            in.whole.push_back({b.name, path, cached.report, &cached.image});
            continue;
        }
        in.streamed.push_back({b.name, path, {}});
        in.sources.push_back(comp::open_band_source(path, ro));
        in.bands.emplace_back(in.sources.back()->display(), comp::Box{});
        in.extents[b.name] = in.sources.back()->data();
        in.inputs[b.name] = &in.bands.back();
    }
    s.images = std::move(next);
    return in;
}

// What a streamed frame held at its peak, as its plan says: the band buffers, decoders and
// sink (StreamStats::peak_bytes), and every whole image the Graph read (renders, load()
// images, inputs read whole).
std::size_t streamed_frame_bytes(const expr::Lowered& low, const StreamedInputs& in, const comp::StreamStats& st) {
    std::size_t bytes = st.peak_bytes;
    for (const comp::Image* im : low.graph.inputs_read({low.result})) {
        const bool band = std::any_of(in.bands.begin(), in.bands.end(), [&](const comp::Image& b) { return &b == im; }) ||
                          std::any_of(low.streamed.begin(), low.streamed.end(),
                                      [&](const expr::StreamedValue& v) { return v.band.get() == im; });
        if (!band) bytes += image_bytes(*im);
    }
    return bytes;
}

// A frame evaluated band by band (comp::stream): inputs are read a band of rows at a time
// (EXR; other formats are decoded whole by their source) and the output written a band at a
// time, so peak memory is a few bands per input, not whole images. In a sequence, inputs
// without a frame pattern stay the same and are read once, whole.
std::size_t stream_frame(Session& s, int f, const std::string& out_path) {
    auto start = std::chrono::steady_clock::now();
    StreamedInputs in = open_inputs(s, f);
    std::vector<comp::StreamInput> streamed;
    for (std::size_t j = 0; j < in.sources.size(); ++j) streamed.push_back({in.sources[j].get(), &in.bands[j]});
    auto opened = std::chrono::steady_clock::now();

    expr::Lowered low = s.evaluator.lower(in.inputs, f, in.extents, in.deep_files);  // renders what the script needs
    for (const expr::StreamedValue& v : low.streamed) streamed.push_back({v.source.get(), v.band.get()});
    auto lowered = std::chrono::steady_clock::now();
    const comp::Box data = low.graph.extent(low.result);
    const comp::Box frame = low.graph.display(low.result);
    std::vector<comp::cli::ReadInput> read = in.reads();
    add_deep_reads(read, low);
    add_script_reads(read, low.reads);
    std::unique_ptr<comp::BandSink> sink =
        comp::open_band_sink(out_path, frame, data,
                             s.write_options(read, comp::pass_through(low.graph, low.result)));
    // NaN/Inf in a streamed input is known only once its last band is read.
    auto all_read = [&] {
        read = in.reads();
        add_deep_reads(read, low);
        add_script_reads(read, low.reads);
        if (s.options.strict) comp::cli::refuse_nonfinite(read);
    };
    sink = comp::cli::checked_sink(std::move(sink), all_read);
    if (s.job.frames.size() == 1 && isatty(2) && !s.options.verbose)  // a sequence has its own line
        sink = comp::cli::band_progress_sink(std::move(sink), data);
    const comp::StreamStats st = comp::stream(low.graph, low.result, streamed, *sink, s.eval);
    std::cerr << comp::cli::input_notes(read, s.options.verbose) << comp::cli::output_note(out_path, sink->report());
    if (s.options.verbose) {
        std::ostringstream log;
        if (s.job.sequence) log << "frame " << f << ":\n";
        log << low.description << comp::cli::kept_note(out_path, sink->report());
        // The program each band ran (the last, shorter band compiles the same steps).
        const comp::Box band{data.x0, data.y0, data.x1, std::min(data.y1, data.y0 + st.band_rows)};
        if (st.bands > 0) log << low.graph.describe_program(low.result, band, s.eval);
        log << "result: display " << comp::to_string(frame) << ", data " << comp::to_string(data)
            << "\n";
        log << printed("streamed: %d bands of %d rows; band buffers and decoders %.1f MiB; peak resident %.1f MiB\n",
                       st.bands, st.band_rows, double(st.peak_bytes) / (1 << 20), peak_rss_mib());
        log << printed("time: open %.1f ms, render/load %.1f ms, read %.1f ms, evaluate %.1f ms, write %.1f ms%s -> %s\n",
                       ms(start, opened), ms(opened, lowered), st.read_seconds * 1e3, st.eval_seconds * 1e3,
                       st.write_seconds * 1e3, st.write_overlapped ? " (beside the next band's read)" : "",
                       out_path.c_str());
        comp::cli::write_log(log.str());
    }
    return streamed_frame_bytes(low, in, st);
}

// A deep result of deep inputs (Script::deep_streams) written band by band: each band of
// rows read from the files, merged, held out or tidied, and written (comp::DeepWriter), so
// peak memory is the files' sample counts plus a band of samples per file.
std::size_t stream_deep_frame(Session& s, int f, const std::string& out_path) {
    auto start = std::chrono::steady_clock::now();
    expr::DeepFiles files;
    for (std::size_t i = 0; i < s.job.bindings.size(); ++i)
        if (s.used[i]) files[s.job.bindings[i].name] = s.job.at_frame(s.job.bindings[i].file, f);
    std::vector<std::string> names;
    comp::DeepBands value = s.evaluator.deep_result_bands(f, files, names);
    check_deep_output(out_path, deep_result_text);
    comp::DeepWriter out(out_path, value.display(), value.data(), s.write.data_type, s.write.compression);
    constexpr int rows = 64;
    comp::DeepImage band;
    std::size_t band_bytes = 0;
    int bands = 0;
    for (int y0 = value.data().y0; y0 < value.data().y1; y0 += rows, ++bands) {
        value.read(y0, std::min(value.data().y1, y0 + rows), band);
        out.write(band);
        band_bytes = std::max(band_bytes, std::size_t(band.sample_count()) * sizeof(comp::DeepSample));
    }
    std::vector<comp::cli::ReadInput> read;
    add_deep_reads(read, value, names, nullptr);
    std::cerr << comp::cli::input_notes(read, s.options.verbose);
    if (s.options.strict) comp::cli::refuse_nonfinite(read);  // before anything is published
    out.commit();
    const std::size_t bytes = value.resident_bytes() + band_bytes;
    if (s.options.verbose)
        comp::cli::write_log(printed("streamed deep: %d bands of %d rows; band buffers and counts %.1f MiB; peak resident "
                                     "%.1f MiB; %.1f ms -> %s\n",
                                     bands, rows, double(bytes) / (1 << 20), peak_rss_mib(),
                                     ms(start, std::chrono::steady_clock::now()), out_path.c_str()));
    return bytes;
}

// Writes frames with an Evaluator and a Session of its own: frames in flight share nothing
// they change (cli/sequence.h).
class FrameWriter : public comp::cli::FrameWorker {
  public:
    FrameWriter(const Options& o, const Job& job, const expr::Script& script, std::unique_ptr<expr::Evaluator> e,
                const comp::EvalOptions& eval, const comp::WriteOptions& wo)
        : evaluator_(std::move(e)), session_{o, job, script.input_used, *evaluator_, eval, wo, {}, false, {}} {
        session_.whole = script.scales() || (script.uses_depth() && !script.deep_streams());
        session_.deep_inputs = script.options.deep_inputs;
        deep_result_ = script.deep_result();
    }
    std::size_t write_frame(int f) override {
        const std::string out_path = session_.job.at_frame(session_.options.output, f);
        if (!session_.job.saves.empty() || session_.whole) return whole_frame(session_, f, out_path);
        return deep_result_ ? stream_deep_frame(session_, f, out_path) : stream_frame(session_, f, out_path);
    }

  private:
    std::unique_ptr<expr::Evaluator> evaluator_;
    Session session_;
    bool deep_result_ = false;  // written by stream_deep_frame unless the frame is evaluated whole
};

// The frames of the job, k at once where that is faster (cli/sequence.h). The first worker
// takes over the Evaluator that checked the frames (its scenes are loaded already).
void write_frames(const Options& o, const Job& job, const expr::Script& script, const expr::EvaluateOptions& eo,
                  std::unique_ptr<expr::Evaluator> checked, const comp::WriteOptions& wo) {
    comp::cli::SequenceOptions so;
    so.threads = o.threads;
    so.parallel_frames = o.parallel_frames;
    so.memory_budget = comp::memory_budget();
    so.progress = job.sequence && job.frames.size() > 1 && isatty(2) && !o.verbose;
    so.verbose = o.verbose;
    auto make_worker = [&](int threads) -> std::unique_ptr<comp::cli::FrameWorker> {
        expr::EvaluateOptions mine = eo;
        mine.eval.threads = threads;
        mine.render_threads = threads;
        std::unique_ptr<expr::Evaluator> e =
            checked && threads == o.threads ? std::move(checked) : std::make_unique<expr::Evaluator>(script, mine);
        return std::make_unique<FrameWriter>(o, job, script, std::move(e), mine.eval, wo);
    };
    comp::cli::run_sequence(job.frames, so, make_worker);
}

// A bad --data-type, --compression or --output-colorspace for the files written is a usage
// error found before anything is rendered (comp::OptionError), named by the target file.
void check_outputs(const Options& o, const Job& job, const comp::WriteOptions& wo) {
    if (job.frames.empty()) return;  // a --task share with no frames writes nothing
    if (!o.output.empty()) comp::check_output(job.at_frame(o.output, job.frames.front()), wo);
    for (const auto& s : job.saves) comp::check_output(job.at_frame(s.file, job.frames.front()), wo);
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

int run(const Options& given) {
    Options o = given;
    apply_memory_budget(o);
    Job job = parse_job(o);
    comp::cli::StdioFiles stdio;  // NAME=- and -o png:-, through temporaries
    for (auto& b : job.bindings) b.file = stdio.input(b.file);
    o.output = stdio.output(o.output, job.frames.size() > 1);
    expr::Script script = compile_script(o, job);
    expr::EvaluateOptions eo;
    apply_colorspaces(o, job, script, eo);
    apply_input_choices(o, job, script);
    std::cerr << script.format_diagnostics();
    if (!script.ok()) return exit_usage;
    if (!job.sequence)
        for (const std::string& path : comp::cli::load_frame_patterns(script))
            std::cerr << "comp: hint: load(\"" << path << "\") has a frame pattern (#### or %04d) but no --frames was "
                      << "given, so it reads frame 0 (" << expr::expand_frame(path, 0)
                      << "); give --frames (e.g. --frames 1-48) for a sequence\n";

    eo.eval.threads = o.threads;
    eo.eval.precision = o.float64 ? comp::Precision::Float64 : comp::Precision::Float32;
    eo.render_threads = o.threads;
    // One frame: its renders are drawn band by band into the composite (stream_frame). In a
    // sequence each is drawn whole once and kept for every frame.
    eo.stream_renders = job.frames.size() == 1;
    auto evaluator = std::make_unique<expr::Evaluator>(script, eo);
    const std::vector<int> skipped = check_before_writing(o, job, script, *evaluator);
    comp::WriteOptions wo = o.encoding;
    wo.colorspace = o.output_colorspace;
    wo.data_type = o.data_type;
    wo.compression = o.compression;
    wo.strict = o.strict;
    wo.force_rgba = o.rgba;
    check_outputs(o, job, wo);
    if (script.deep_result() && !o.output.empty() && !job.frames.empty())
        check_deep_output(job.at_frame(o.output, job.frames.front()), deep_result_text);
    for (std::size_t k = 0; k < job.saves.size() && !job.frames.empty(); ++k)
        if (script.save_is_deep(k))
            check_deep_output(job.at_frame(job.saves[k].file, job.frames.front()),
                              "--save " + job.saves[k].name + ": a deep image");
    if (o.check) {
        if (o.verbose && skipped.empty())
            std::cerr << "comp: " << (o.text_given ? "-e" : job.script_path) << " is valid\n";
        return skipped.empty() ? 0 : exit_runtime;
    }
    skip_written_frames(o, job, script, *evaluator);
    write_frames(o, job, script, eo, std::move(evaluator), wo);
    stdio.send();
    if (skipped.empty()) return 0;
    std::cerr << "comp: frames " << comp::cli::format_frame_list(skipped) << " were not written (inputs missing)\n";
    return exit_runtime;
}

}  // namespace

int main(int argc, char** argv) {
    comp::install_signal_cleanup();  // no .tmp file left behind by Ctrl-C, kill or a closed terminal
    Options o;
    CLI::App app{"comp: composite images with Porter-Duff expressions.\n\n"
                 "  comp [options] SCRIPT_FILE [NAME=FILE ...]\n"
                 "  comp [options] -e 'TEXT' [NAME=FILE ...]\n",
                 "comp"};
    app.footer(comp::cli::help_footer());
    app.set_version_flag("--version", comp::cli::version_text(), "print comp's version and exit");
    bool man = false, completion = false;
    app.add_flag("--man", man, "print the help as a man page")->group("");  // for the build: cli/CMakeLists.txt
    app.add_flag("--bash-completion", completion, "print a bash completion script")->group("");
    app.add_option("args", o.positional, "the script file (unless -e), then NAME=FILE bindings");
    auto* text = app.add_option("-e,--expression", o.text, "the script text itself instead of a file");
    app.add_option("-o,--output", o.output, "write the result here (required unless --check)");
    app.add_option("--save", o.saves, "also write the named intermediate value (repeatable; a deep value as a deep EXR)")->type_name("NAME=FILE");
    app.add_option("--colorspace", o.colorspaces, "read input NAME as colour space CS (repeatable)")
        ->type_name("NAME=CS");
    app.add_option("--layer", o.layers, "read input NAME's AOV layer LAYER of a multi-layer EXR (repeatable)")
        ->type_name("NAME=LAYER");
    app.add_option("--part", o.parts, "read part PART (a name or an index) of input NAME's multi-part EXR (repeatable)")
        ->type_name("NAME=PART");
    app.add_option("--output-colorspace", o.output_colorspace, "colour space of the written files");
    app.add_option("--data-type", o.data_type, "pixel type of the written files (default: the inputs', where the format stores it)")
        ->check(CLI::IsMember({"half", "float", "uint8", "uint16"}));
    app.add_option("--compression", o.compression, "compression of the written files (e.g. zip, piz, none; PNG: zip:0-9, default zip:2; "
                   "EXR zip/zips: ISA-L's fast deflate, zip:N libdeflate's level N, ~2 % smaller, ~4x the deflate CPU)");
    app.add_option("--quality", o.encoding.quality, "JPEG quality, 1-100 (default 95)")->check(CLI::Range(1, 100));
    app.add_option("--subsampling", o.encoding.subsampling, "JPEG chroma subsampling (default 420)")
        ->check(CLI::IsMember({"444", "422", "420"}));
    app.add_option("--png-filter", o.encoding.png_filter, "PNG row filter (default up; with --compression zip:N)")
        ->check(CLI::IsMember({"none", "sub", "up", "avg", "paeth", "all"}));
    app.add_flag("--strict", o.strict,
                 "refuse to write what would lose values (clamped, half overflow, NaN/Inf inputs) instead of warning");
    app.add_flag("--rgba", o.rgba, "always write R, G, B, A (default: grey or RGB inputs give grey or RGB files)");
    app.add_flag("--float64", o.float64,
                 "composite in double precision (slower: 2-3x in memory), for long chains and float outputs; 8-bit PNG/JPEG "
                 "outputs of 8-bit inputs are correctly rounded against the exact composite with or without it");
    app.add_option("--threads", o.threads, "threads to use, at most 1024; 0: all")
        ->check(CLI::Validator(check_threads, "0..1024"));
    app.add_option("--memory", o.memory, "the most memory one input may make comp allocate (e.g. 4G, 512M)")
        ->type_name("SIZE");
    app.add_option("--frames", o.frames,
                   "process these frames: A-B, A-BxSTEP, lists (1,5,10-20); #### or %04d in file names, `frame` in "
                   "scripts")
        ->type_name("LIST");
    app.add_option("--parallel-frames", o.parallel_frames,
                   "frames at once (0: chosen from --threads and the memory budget; 1: one after another)")
        ->type_name("N")
        ->check(CLI::Range(0, 1024));
    app.add_flag("--skip-missing", o.skip_missing,
                 "write the frames whose inputs are there, list the others, exit 1 (default: write nothing)");
    app.add_flag("--resume", o.resume, "skip frames whose outputs are complete and newer than their inputs");
    app.add_option("--task", o.task, "take task I's share of N tasks' frames (e.g. $SLURM_ARRAY_TASK_ID/4)")
        ->type_name("I/N");
    app.add_option("--chunk", o.chunk, "with --task: frames a task takes at a time (default: one chunk a task)")
        ->type_name("K")
        ->check(CLI::Range(1, 1000000));
    app.add_flag("-v,--verbose", o.verbose, "print the DAG, the compiled program, extents and times on stderr");
    app.add_flag("--check", o.check, "parse and validate (inputs exist and are readable) without rendering");
    app.add_flag("--list-operators", o.list_operators, "print every operator with its formula and extent");
    app.add_flag("--markdown", o.markdown, "with --list-operators: as Markdown tables");
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ExtrasError& e) {
        const std::string unknown = comp::cli::unknown_options(app, app.remaining());
        if (unknown.empty()) app.exit(e);
        else std::cerr << unknown << "Run with --help for more information.\n";
        return exit_usage;
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return exit_usage;
    }
    if (man || completion) {
        std::cout << (man ? comp::cli::man_page(app) : comp::cli::bash_completion(app));
        return 0;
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
    } catch (const comp::cli::Reported& e) {
        return e.status;
    } catch (const comp::expr::ScriptError& e) {
        std::cerr << e.what();
        return exit_usage;
    } catch (const comp::OptionError& e) {
        std::cerr << "comp: " << e.what() << "\n";
        return exit_usage;
    } catch (const comp::Error& e) {
        std::cerr << "comp: " << e.what() << "\n";
        return exit_runtime;
    } catch (const std::exception& e) {
        std::cerr << "comp: " << e.what() << "\n";
        return exit_runtime;
    }
}
