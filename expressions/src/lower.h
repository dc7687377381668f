// comp::expr (internal) — lowering: a plain walk of the checked form into one comp::Graph
// for one frame. What the script's names stand for comes in explicitly (Bindings); the
// numbers come folded for the frame.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "comp/expr/script.h"
#include "resources.h"

namespace comp::expr::detail {

// What a frame's lowering binds the script to.
struct Bindings {
    const Inputs& images;      // the script's inputs, by name
    const BandExtents& bands;  // the inputs among them that are band buffers (streaming), with their whole data windows
    Resources& resources;      // load() images and planned render()s
    const DeepInputs& deep;    // the deep inputs, by name
    const DeepFiles& deep_files;  // streaming: the deep inputs' files, read band by band
    bool stream_renders = false;  // streaming: renders drawn band by band (EvaluateOptions::stream_renders)
};

// The numbers of one frame: every number statement's value (fold_statements).
struct FrameNumbers {
    int frame = 0;
    std::vector<double> values;
};

// The Graph of one frame's live image statements, and the inputs they name.
class Lowering {
  public:
    Lowering(const Script& script, const Bindings& bindings, const FrameNumbers& numbers, const GraphOptions& options);

    // Lowers every live image statement, in order. A failure says which statement it was in.
    void lower_statements();
    // The node of statement `index` (after lower_statements; -1 if it is not live).
    NodeId statement(int index) const { return statements_.at(std::size_t(index)); }
    NodeId result() const { return statement(script_.result); }
    // The result when it is deep (Script::deep_result), computed by lower_statements; moved out.
    DeepImage take_deep_result() { return std::move(deep_result_); }
    // The result when it is flatten() or zover(): the image the depth library computed,
    // with its depth channel, which the Graph (colour and alpha only) would drop. nullptr
    // for any other result.
    const Image* depth_result();
    // The node of the value CompileOptions::saves[save] names.
    NodeId saved(std::size_t save);
    // A deep saved value (Script::save_is_deep), computed once for the frame.
    const DeepImage& saved_deep(std::size_t save);

    const Graph& graph() const { return graph_; }
    Graph release_graph() { return std::move(graph_); }
    std::vector<StreamedValue> release_streamed() { return std::move(streamed_); }
    // The deep result as operations over the deep files (Script::deep_streams).
    DeepBands result_bands(std::vector<std::string>& inputs) const {
        return deep_bands(script_.ast.statements[std::size_t(script_.result)].expr, inputs);
    }

  private:
    NodeId lower(ExprId id, const std::string& label);
    NodeId call(ExprId id, const std::string& label);
    NodeId place(FunctionKind kind, const Arguments& args);  // translate, crop, reformat
    // The node of input `index`, added on first use. Throws if the caller bound no image to
    // it (with `bind_hint`, the message says how to bind one).
    NodeId input(int index, bool bind_hint);
    const Image& bound_image(int index, bool bind_hint) const;
    // Values computed outside the Graph by the deep and depth library (comp/deep.h,
    // comp/depth.h), kept by the Resources for the frame: a deep value, a flat image that
    // keeps its Z (a load, an input, a render drawn now, flatten(), zover()), and a flat
    // composite evaluated through the Graph (for deepen(X, z)).
    const DeepImage& deep(ExprId id);
    const DeepImage& deep_call(ExprId id);
    const DeepImage& deep_statement(int index);   // memoized for the frame
    const DeepImage& deep_input(int index) const;  // a bound deep input
    const Image& with_z(ExprId id, const std::string& label);
    // flatten(D) of deep files, streamed (Bindings::deep_files): a band input whose source
    // computes D band by band.
    NodeId streamed_flatten(ExprId id, const std::string& label);
    // A render() drawn band by band (Bindings::stream_renders): a band input whose source is
    // the plan's, one per plan however many calls name the same render.
    NodeId streamed_render(PlannedRender& render, std::string name);
    NodeId add_streamed(StreamedValue v);
    DeepBands deep_bands(ExprId id, std::vector<std::string>& inputs) const;
    Image evaluated(ExprId id);

    const Script& script_;
    const Bindings& bindings_;
    const FrameNumbers& numbers_;
    Graph graph_;
    std::vector<NodeId> statements_;  // parallel to Ast::statements; -1 where not lowered
    std::vector<NodeId> inputs_;      // parallel to CompileOptions::inputs; -1 until named
    std::map<int, const DeepImage*> deep_statements_;  // deep statements evaluated so far
    std::map<ExprId, const Image*> with_z_;             // flatten() and zover() evaluated so far
    DeepImage deep_result_;
    std::vector<StreamedValue> streamed_;
    std::map<const PlannedRender*, const Image*> streamed_renders_;  // their band buffers
};

}  // namespace comp::expr::detail
