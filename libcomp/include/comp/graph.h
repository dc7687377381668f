// comp — expression DAGs and their fused, tiled evaluation.
//
// A Graph is a DAG of operators over input images. Building it does the checking
// (parameters finite, moved boxes within 32 bits), the sharing (the same operator on the
// same operands is one node: a name used twice is evaluated once) and the exact
// simplifications (X over clear -> X, dissolve(X, 1) -> X, ...), so evaluating it cannot
// fail. Evaluation cuts the result's extent into row spans of a few hundred pixels and runs
// the whole DAG over each span with intermediates in small per-thread buffers: one read of
// each input pixel, one write of each output pixel, no whole-image temporaries. The eager
// API (composite.h) is a one-node Graph, so fused and eager results agree bit for bit.
//
// Every node has a frame (display window) besides its extent: an input's is its image's,
// a binary operator's is its right operand's, B's (Nuke's Merge: the result takes B's
// format, and its data is what the extent rule says, the union of bounding boxes for
// `over`); translate and crop keep their operand's, reframe and resample set one. Operands
// whose frames differ composite without complaint: `logo over plate` is a plate-sized image.
//
// The builder is graph.cpp; how a root is evaluated (the compiled program of steps and
// slots, and the tile loop) is the executor's, libcomp/src/program.h, which
// describe_program prints.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "comp/error.h"
#include "comp/image.h"
#include "comp/ops.h"

namespace comp {

using NodeId = int;

enum class Precision {
    Float32,  // intermediates in float: the default
    Float64,  // intermediates in double, rounded to float once at the output (long chains)
};

struct EvalOptions {
    int threads = 0;           // 0: all hardware threads
    // Length of the row spans the DAG runs over; 0: chosen from the DAG so that all its
    // slot buffers together stay near 192 KiB (L2), between 256 and 4096 pixels. The
    // result does not depend on it, only the speed.
    int span_pixels = 0;
    Precision precision = Precision::Float32;
};

// The filter of Graph::resample, separable and applied to premultiplied values. Lanczos3 is
// OpenImageIO's and Nuke's usual choice for photographs (sharp, slight ringing); Mitchell
// (Mitchell-Netravali B = C = 1/3) rings less.
enum class ResampleFilter { Lanczos3, Mitchell };
std::string_view resample_filter_name(ResampleFilter f);           // "lanczos3", "mitchell"
std::optional<ResampleFilter> find_resample_filter(std::string_view name);

struct GraphOptions {
    bool simplify = true;      // exact algebraic simplification while building
    bool share = true;         // one node per distinct (operator, operands)
};

class Graph;
namespace detail {
struct GraphNode;  // what a node holds: libcomp's own (src/graph_node.h)
const GraphNode& node(const Graph& g, NodeId id);
const Image* materialized(const Graph& g, NodeId id);
}  // namespace detail

class Graph {
  public:
    explicit Graph(GraphOptions options = {});
    // Out of line: a node is an incomplete type here.
    Graph(const Graph&);
    Graph(Graph&&) noexcept;
    Graph& operator=(const Graph&);
    Graph& operator=(Graph&&) noexcept;
    ~Graph();

    // An input image. The Graph keeps a pointer: the image must outlive the Graph.
    NodeId input(const Image& image, std::string name = {});
    // A streamed input: `band` holds only the rows being evaluated (the caller refills it
    // between evaluate_into calls); `data` is the input's whole data window, which fixes
    // the node's extent. band.display() is the input's display window.
    NodeId input_band(const Image& band, const Box& data, std::string name = {});
    // An input whose pixels are filled in before evaluation, covering `extent`: e.g. a render
    // planned now (its extent known from the vertex stage) and drawn only if the simplified
    // Graph still reads it. `image` must be the object that will hold the pixels.
    NodeId input_pending(const Image& image, const Box& extent, std::string name = {});
    // The Graph keeps a pointer to every input, so a temporary (`g.input(comp::read(f))`)
    // would dangle before the Graph is evaluated: it does not compile. Keep the image in a
    // variable that outlives the Graph.
    NodeId input(Image&& image, std::string name = {}) = delete;
    NodeId input_band(Image&& band, const Box& data, std::string name = {}) = delete;
    NodeId input_pending(Image&& image, const Box& extent, std::string name = {}) = delete;
    NodeId clear();
    NodeId binary(BinaryOp op, NodeId a, NodeId b);
    // darken / dissolve / opaque. The parameter must be finite; values outside [0, 1] are
    // taken as given (the expression language checks ranges and says so).
    NodeId unary(UnaryOp op, NodeId a, float parameter);
    // Placement and framing (libcomp/src/placement.cpp). translate moves a's data by whole
    // pixels and keeps its frame (as oiiotool's --paste and Nuke's Transform do); crop keeps
    // a's values inside `box` and its frame (oiiotool's --crop, Nuke's Crop); reframe gives a
    // the frame `frame` and leaves its pixels where they are. All three are pure extent and
    // offset changes: they are pushed to the inputs, so the fused pass reads each input at
    // its offset and nothing is copied. Throws comp::Error when a moved box would leave the
    // 32-bit range of a Box.
    NodeId translate(NodeId a, int dx, int dy);
    NodeId crop(NodeId a, const Box& box);
    NodeId reframe(NodeId a, const Box& frame);
    // a scaled to fill the frame [0,w)x[0,h) with a separable filter (libcomp/src/resample.cpp):
    // a's frame is mapped onto the new one, pixel centres to pixel centres. Its operand is
    // materialized (evaluated whole, once, on first use) when the result is evaluated, so a
    // resample may not read band inputs (Graph::input_band): comp::Error says so.
    NodeId resample(NodeId a, int width, int height, ResampleFilter filter = ResampleFilter::Lanczos3);

    std::size_t size() const;
    const Box& extent(NodeId id) const;
    // The frame (display window) of a node's value: what an output of it is written with.
    const Box& display(NodeId id) const;
    // The display window of the first input (empty while there are none). A result's frame
    // is display(root); this is kept for callers from when every input had to share one.
    const Box& display() const { return display_; }
    bool is_clear(NodeId id) const;
    bool is_input(NodeId id) const;
    // The images of the input nodes the values at `roots` read (after simplification), each
    // once, in the order the schedules first reach them.
    std::vector<const Image*> inputs_read(const std::vector<NodeId>& roots) const;
    // Copies the DAG under `root` into `into`, with every non-input node found in `values`
    // replaced by an input reading that image (named "saved %<id>"); returns root's id in
    // `into`. The copy goes through into's builder calls, so it is shared and simplified by
    // into's options; inputs keep their extents.
    NodeId substitute(NodeId root, const std::map<NodeId, const Image*>& values, Graph& into) const;

    // The nodes `root` depends on, operands before users (root last).
    std::vector<NodeId> schedule(NodeId root) const;
    // into_resamples false: a resample is a leaf (what the fused program runs, since it reads
    // the resample's materialized image instead of its operand).
    std::vector<NodeId> schedule(NodeId root, bool into_resamples) const;
    // The part of `image` (an input's image or band buffer) that evaluating root over
    // `region` reads: the hull of what each input node reading it needs, moved back by its
    // offset. Empty when root does not read it there. Streaming reads each band's rows by it.
    Box read_region(NodeId root, const Image& image, const Box& region) const;
    // A readable listing of the DAG under root: one node a line, with extents.
    std::string describe(NodeId root) const;
    // The compiled program that evaluate_into(root, out) runs for an output whose data window
    // is `region`: one line a step with its slot or "in place in the output", the slot count,
    // the span length, the store mode (in place / non-temporal / slot copy), the precision —
    // for -v, the way Skia's raster pipeline prints its stages.
    std::string describe_program(NodeId root, const Box& region, const EvalOptions& options = {}) const;

    // The value of root over its whole extent. Z is carried, not composited: the result has
    // a depth channel when its pass-through input has one (comp/pass_through.h), holding
    // that input's Z where it is present and +inf elsewhere.
    Image evaluate(NodeId root, const EvalOptions& options = {}) const;
    // The value of root over out.data() only (zero where that lies outside root's extent):
    // a band of rows for streaming, or any region of interest. Every pixel of out is written,
    // and its depth too when out has a depth channel (as evaluate's).
    void evaluate_into(NodeId root, Image& out, const EvalOptions& options = {}) const;

  private:
    using Node = detail::GraphNode;
    friend const Node& detail::node(const Graph& g, NodeId id);
    friend const Image* detail::materialized(const Graph& g, NodeId id);

    NodeId add(Node n);
    NodeId add_input(const Image& image, const Box& extent, std::string name);
    NodeId with_frame(NodeId id, const Box& frame);
    NodeId clear_framed(const Box& frame);
    // The DAG under root built again with every leaf (input or resample) moved and clipped.
    NodeId place(NodeId root, int dx, int dy, const Box& clip);
    void materialize(NodeId root) const;
    void ensure_materialized();
    std::string node_text(NodeId id) const;
    NodeId find_shared(const Node& n) const;
    void check_id(NodeId id) const;
    void note_display(const Box& display);

    GraphOptions options_;
    std::vector<Node> nodes_;
    // (kind, operator, unary, parameter bits, a, b, image, frame and placement)
    std::map<std::tuple<int, int, int, std::uint32_t, int, int, const Image*, std::array<int, 13>>, NodeId> shared_;
    Box display_{};
    bool have_display_ = false;
    // Resampled images, made on first evaluation (placement.cpp); a copy of the Graph shares
    // them, since its node ids mean the same nodes.
    struct Materialized;
    std::shared_ptr<Materialized> materialized_;
};

}  // namespace comp
