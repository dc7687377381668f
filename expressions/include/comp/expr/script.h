// comp::expr — the library entry points: compile a script, then evaluate it.
//
//     comp::expr::Script s = comp::expr::compile("D = (A in C) over B", "-e", {.inputs = {"A", "B", "C"}});
//     if (!s.ok()) { std::cerr << s.format_diagnostics(); return 2; }
//     comp::Image d = comp::expr::evaluate(s, {{"A", &a}, {"B", &b}, {"C", &c}});
//
// compile() parses and checks: every name defined before use (so there are no cycles),
// types (number / per-frame number / image; strings and lists only as arguments of load and
// render), argument counts, keyword arguments, constant parameter ranges, and which
// statements reach the result; what it resolves is kept as the checked form (checked.h).
// evaluate() folds the numbers for one frame, lowers the statements the result depends on
// into one comp::Graph (which shares, simplifies and runs the fused, tiled evaluation) by
// walking the checked form, and reads or renders only the images that are needed.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "comp/deep.h"
#include "comp/error.h"
#include "comp/expr/ast.h"
#include "comp/expr/checked.h"
#include "comp/expr/diagnostic.h"
#include "comp/graph.h"
#include "comp/image.h"
#include "comp/io.h"
#include "comp/pass_through.h"

namespace comp::expr {

struct CompileOptions {
    std::vector<std::string> inputs;  // names bound outside the script (NAME=FILE)
    std::vector<std::string> saves;   // names the caller also wants (--save): they count as used
    bool frames = false;              // a sequence is processed: `frame` is defined
    // Inputs whose files are deep EXRs (the caller looks: comp::is_deep_exr): their values
    // are deep images. A load() is deep when its file is, looked at when compiling (a
    // frame-numbered path at `first_frame`).
    std::vector<std::string> deep_inputs;
    int first_frame = 0;
};

// What the check phase learnt about one statement.
struct StatementInfo {
    Type type = Type::Error;
    bool per_frame = false;  // a number that depends on `frame` (folded per frame)
    double value = 0;        // a constant number, folded at compile time
    bool live = false;       // the result or a saved value depends on it
    // A flat image that keeps a depth channel when evaluated (a load(), a bound input, a
    // depth render, flatten(), zover()): what zover() and deepen(X) need. A composite
    // through the fused Graph carries colour and alpha only.
    bool has_z = false;
};

// A compiled script. Read-only once compile() returns; evaluation never changes it.
struct Script {
    Source source;
    Ast ast;
    CompileOptions options;
    std::string base_dir;                  // load() and render() paths are relative to it
    std::vector<Diagnostic> diagnostics;   // errors and warnings, in source order
    std::vector<StatementInfo> statements; // parallel to ast.statements
    std::vector<bool> input_used;          // parallel to options.inputs
    int result = -1;                       // the statement whose value is the result
    std::map<std::string, int, std::less<>> names;  // statement name -> first statement defining it
    CheckedScript checked;                 // what the check phase resolved (comp/expr/checked.h)

    bool ok() const { return !has_errors(diagnostics); }
    std::string format_diagnostics() const { return format(diagnostics, source); }
    // The statement defining `name`, or -1.
    int find(std::string_view name) const;
    // Whether `name` is defined by a statement whose value is a load() call (`P = load(...)`),
    // which is what --colorspace NAME=CS can apply to. Answered even for a script with errors.
    bool is_load_statement(std::string_view name) const;
    // Whether a live reformat() scales (resize="scale", the default): a scaled image is
    // filtered from its operand's neighbouring pixels, so the operand is evaluated whole and
    // the command reads every input whole instead of band by band.
    bool scales() const;
    // Whether the result is a deep image (written as a deep EXR), and whether any live value
    // is deep or computed by the depth library (flatten(), zover()): those are evaluated
    // whole outside the Graph, so the command then reads its inputs whole.
    bool deep_result() const;
    // Whether CompileOptions::saves[k] names a deep value (a deep statement or a deep
    // input): it is saved as a deep image (Evaluation::saved_deep).
    bool save_is_deep(std::size_t k) const;
    bool uses_depth() const;
    // Whether its depth and deep values can all be computed a band of rows at a time, so
    // the command streams the frame (docs/deep.md): every flatten() and a deep result are
    // deep inputs combined by over, out and tidy (comp::DeepBands), and nothing else needs
    // depth (zover, deepen, a deep load() or render()).
    bool deep_streams() const;
    // Whether the deep value at `id` is deep inputs combined by over, out and tidy only.
    bool deep_of_inputs(ExprId id) const;
};

// Never throws for a bad script: the diagnostics say what is wrong. base_dir: the folder
// relative paths in load()/render() start from (empty: the working directory).
Script compile(std::string text, std::string source_name, CompileOptions options = {},
               std::string base_dir = {});
// Reads the file (comp::IoError if it cannot) and compiles it relative to its folder.
Script compile_file(const std::string& path, CompileOptions options = {});

// A script error that only shows while evaluating (a per-frame parameter out of range at
// some frame, or evaluating a script that did not compile). The CLI exits 2 for these and
// 1 for every other comp::Error (unreadable files, mismatched windows, ...).
class ScriptError : public comp::Error {
  public:
    ScriptError(const std::string& formatted, std::vector<Diagnostic> diagnostics)
        : comp::Error(formatted), diagnostics_(std::move(diagnostics)) {}
    const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

  private:
    std::vector<Diagnostic> diagnostics_;
};

// Images bound to the script's inputs, by name. Not copied: they must outlive evaluation.
using Inputs = std::map<std::string, const Image*, std::less<>>;
// Deep images bound to the inputs CompileOptions::deep_inputs names. Not copied either.
using DeepInputs = std::map<std::string, const DeepImage*, std::less<>>;

struct EvaluateOptions {
    EvalOptions eval;                 // threads, span length, precision
    GraphOptions graph;               // sharing and simplification (on by default)
    int render_threads = 0;           // for render(); 0: all
    // Evaluator::lower: a render() the Graph reads is a streamed value (Lowered::streamed),
    // drawn a band at a time as the composite reads it (raster::RenderPlan::bands), never
    // held whole. For a caller that lowers one frame: a render is the same in every frame,
    // and drawn whole it is kept for the next (off, the default, keeps every render whole).
    bool stream_renders = false;
    // Colour space overrides for `NAME = load(...)` statements, by statement name.
    std::map<std::string, std::string> colorspaces;
};

struct Evaluation {
    Image result;                        // empty when the result is deep
    std::optional<DeepImage> deep;       // the result, when it is a deep image (Script::deep_result)
    std::map<std::string, Image> saved;  // the flat values named in CompileOptions::saves
    std::map<std::string, DeepImage> saved_deep;  // the deep ones (Script::save_is_deep)
    std::string description;             // the DAG (Graph::describe) of what was evaluated
    // The compiled program (Graph::describe_program) of each value evaluated, headed "# NAME"
    // or "# result" as in `description`: none for a value that is empty or was already
    // evaluated (a saved value that the result or another save is).
    std::string program;
    double prepare_ms = 0;               // building the graph: load() reads and render()s
    double composite_ms = 0;             // the fused evaluation of the saved values and result
    // What the frame's load() and render() calls read (a render counts as float RGBA), for
    // the output's defaults (WriteOptions::follow_inputs); bound inputs are the caller's.
    std::vector<ReadReport> reads;
    // The input each value passes through (comp/pass_through.h: whose metadata and other
    // channels its file keeps), by save name, "" for the result; no input for a render or clear.
    std::map<std::string, PassThrough> kept_from;
};

// For streaming (the CLI's band-by-band path): bound inputs whose Image is a band buffer
// that the caller refills, by name, with each input's whole data window.
using BandExtents = std::map<std::string, Box, std::less<>>;
// For streaming: the deep inputs' files, by name. A script whose deep values are inputs
// combined by over, out and tidy (Script::deep_streams) reads them band by band.
using DeepFiles = std::map<std::string, std::string, std::less<>>;

// A value the lowered Graph reads a band at a time from a source of its own: a flatten()
// of deep files (comp::DeepFlattenSource), or a render() drawn band by band
// (EvaluateOptions::stream_renders). The caller streams it with its own inputs.
struct StreamedValue {
    std::string name;                    // the call, as the script writes it (or its statement's name)
    std::unique_ptr<BandSource> source;
    std::unique_ptr<Image> band;         // the Graph's input (Graph::input_band)
    // A flatten(): the deep operations over the files it reads (their read reports), and the
    // deep inputs those files are bound to, in the order of deep->files(). A render: none.
    const DeepBands* deep = nullptr;
    std::vector<std::string> inputs;
};

// A script lowered to a Graph for one frame but not evaluated: the caller runs it (e.g.
// band by band with comp::stream). It points into the Evaluator's renders and loads and
// into the inputs, so both must outlive it.
struct Lowered {
    Graph graph;
    NodeId result = -1;
    std::string description;  // Graph::describe of the result
    std::vector<ReadReport> reads;  // as Evaluation::reads
    std::vector<StreamedValue> streamed;  // read with the inputs, band by band (comp::StreamInput)
};

// Evaluates a compiled script frame after frame. It keeps what does not change between
// frames: each scene file is loaded once and each distinct render (scene, pass, objects,
// lights, samples) is rendered once; load() files without a frame pattern are read once.
class Evaluator {
  public:
    // Throws ScriptError if the script has errors.
    // The Evaluator keeps a reference to `script`, which must outlive it; a temporary
    // (`Evaluator(compile(text))`) would dangle at once, so it does not compile.
    explicit Evaluator(const Script& script, EvaluateOptions options = {});
    explicit Evaluator(Script&& script, EvaluateOptions options = {}) = delete;
    ~Evaluator();
    Evaluator(const Evaluator&) = delete;
    Evaluator& operator=(const Evaluator&) = delete;

    // Folds every live number at `frame` and checks parameter ranges; throws ScriptError.
    // Cheap: the CLI calls it for every frame before rendering the first.
    void check_frame(int frame) const;
    // The value of number statement `index` at `frame` (for tests and -v).
    double number(int index, int frame) const;
    // The files a frame reads through load() and render() (patterns expanded).
    std::vector<std::string> files(int frame) const;

    // Loads every scene the live render() calls name and checks their objects= and lights=
    // against it (ScriptError with a suggestion for an unknown name; comp::Error for a bad
    // scene file). run() does the same lazily; the CLI calls this first so that a bad name
    // fails before any frame is written, and for --check.
    void check_scenes();

    Evaluation run(const Inputs& inputs, int frame = 0, const DeepInputs& deep = {});
    // A deep result of deep inputs combined by over, out and tidy (Script::deep_streams), as
    // those operations over the files `deep` names, for writing band by band
    // (comp::DeepWriter); `inputs` receives the input each file is bound to, in files() order.
    DeepBands deep_result_bands(int frame, const DeepFiles& deep, std::vector<std::string>& inputs);
    // The result's Graph at `frame`, not evaluated (--save values are not part of it). A deep
    // result is not a Graph: lowering it throws Error (run() evaluates it).
    // The Lowered graph points into this Evaluator's renders and loads, so a temporary
    // Evaluator cannot lower (`Evaluator(s).lower(...)` does not compile).
    // With `deep` (Script::deep_streams), each flatten() of deep inputs is a streamed value.
    Lowered lower(const Inputs& inputs, int frame, const BandExtents& bands = {}, const DeepFiles& deep = {}) &;
    Lowered lower(const Inputs& inputs, int frame, const BandExtents& bands = {}, const DeepFiles& deep = {}) && = delete;

    // What the caches saved: how often each kind of work was actually done.
    struct Stats {
        int scenes_loaded = 0;
        int renders = 0;
        int files_read = 0;  // by load()
    };
    const Stats& stats() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// One-shot: the script's result at `frame`. A deep result throws Error (Evaluator::run gives it).
Image evaluate(const Script& script, const Inputs& inputs, int frame = 0, const EvaluateOptions& options = {});

// Frame-numbered file names: "####" (any run of '#') becomes the frame number padded to as
// many digits; "%d" and "%0Nd" as in printf. Other text is kept as is.
std::string expand_frame(std::string_view pattern, int frame);
bool has_frame_pattern(std::string_view path);

// Names the language reserves (operators, functions, `frame`): not usable as variables.
bool is_reserved(std::string_view name);
// Whether `name` is a valid variable name (letters, digits, '_', not starting with a digit).
bool is_valid_name(std::string_view name);

}  // namespace comp::expr
