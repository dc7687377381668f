// comp::expr (internal) — what a script reads and draws, kept across frames: the scene
// files, the load() images and the render() plans. A render is planned while lowering (the
// rasterizer's vertex stage gives its data window) and drawn only once the Graph is built
// and still reads it, so a render that simplification removes is never shaded.
#pragma once

#include <deque>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "comp/expr/script.h"
#include "comp/raster/render.h"

namespace comp::expr::detail {

// A render() call as the Graph sees it: a pending input (Graph::input_pending) whose
// `image` is empty until drawn, the same object afterwards, covering plan.extent().
struct PlannedRender {
    raster::RenderPlan plan;  // the vertex stage, done once; draw() shades
    Image image;
    bool drawn = false;
    DeepImage deep;           // pass="deep": draw_deep(), once
    bool deep_drawn = false;
};

class Resources {
  public:
    Resources(const Script& script, const EvaluateOptions& options);

    // A new frame: load() files named by a frame pattern are read again; the rest stay.
    void start_frame();
    // The image of load() call `call` at `frame`, read once per (path, colour space).
    // `statement` names the statement whose whole value the call is (its --colorspace
    // override applies), or is empty.
    const Image& load(ExprId call, int frame, const std::string& statement);
    // The plan of render() call `call`: one per distinct request, across statements and frames.
    // Checks objects= and lights= against the scene the first time.
    PlannedRender& plan_render(ExprId call);
    // Draws the planned renders that the values at `roots` of `graph` still read.
    void draw_needed(const Graph& graph, const std::vector<NodeId>& roots);
    // render() call `call` drawn now, whatever the Graph reads: its depth channel is wanted
    // (zover, deepen). render_deep: a pass="deep" call's deep image.
    const Image& render_now(ExprId call);
    const DeepImage& render_deep(ExprId call);
    // Renders drawn band by band as the composite read them (RenderPlan::bands, which
    // lowering asks for), counted once the simplified Graph is known still to read them.
    void count_streamed_renders(int n) { stats_.renders += n; }
    // The deep image of load() call `call` at `frame` (a deep EXR), read once per path.
    const DeepImage& load_deep(ExprId call, int frame);
    // Keeps a value computed outside the Graph (flatten(), zover(), deep operations) until
    // the next frame starts: the Graph and the caller point into it.
    const Image& keep(Image image);
    const DeepImage& keep(DeepImage image);
    const EvalOptions& eval_options() const { return options_.eval; }

    // Loads the scene of every live render() call and checks its objects= and lights=.
    void check_scenes();
    // The files a frame reads through load() and render() (patterns expanded), each once.
    std::vector<std::string> files(int frame) const;

    const Evaluator::Stats& stats() const { return stats_; }
    // What this frame's load() and render() calls read: each load's report, and for a
    // render a float RGBA one (renders count as float inputs, as oiiotool's rule has it).
    const std::vector<ReadReport>& frame_reads() const { return reports_; }

  private:
    std::string resolve(const std::string& path) const;
    const std::string& text(ExprId id) const { return script_.ast.at(id).text; }
    std::vector<std::string> strings(ExprId list) const;
    const raster::Scene& scene(const std::string& path);
    void check_names(ExprId call);

    const Script& script_;
    const EvaluateOptions& options_;
    std::map<std::string, std::shared_ptr<const raster::Scene>> scenes_;
    using RenderKey = std::tuple<std::string, int, std::vector<std::string>, std::vector<std::string>, int>;
    std::map<RenderKey, PlannedRender> renders_;
    struct Loaded {
        Image image;
        bool per_frame;
        ReadReport report;
    };
    // (path, colour space + layer + part)
    std::map<std::pair<std::string, std::string>, Loaded> loads_;
    struct LoadedDeep {
        DeepImage image;
        bool per_frame;
        ReadReport report;  // its NaN/Inf count, said (and refused by --strict) as a flat load's
    };
    std::map<std::string, LoadedDeep> deep_loads_;
    std::deque<Image> kept_;          // this frame's values computed outside the Graph
    std::deque<DeepImage> kept_deep_;
    std::vector<ReadReport> reports_;  // of this frame's load() calls, in lowering order
    Evaluator::Stats stats_;
};

}  // namespace comp::expr::detail
