// comp — deep values a band of rows at a time (comp/deep.h: DeepBands, DeepFlattenSource,
// merge_flatten_files): every file's sample counts at open, then for each band of rows its
// samples, combined by the per-pixel operations and flattened, so peak memory is the counts
// plus a few bands whatever the frame size.
#include <memory>

#include "comp/deep.h"
#include "comp/error.h"
#include "comp/graph.h"
#include "comp/stream.h"

namespace comp {

// One operation of the tree; `a` and `b` are its operands (b only for merge and holdout),
// `reader` a file's. The DeepImages are its band buffers, reused from band to band.
struct DeepBands::Node {
    enum class Op { File, Merge, Holdout, Tidy } op = Op::File;
    std::unique_ptr<DeepReader> reader;
    std::unique_ptr<Node> a, b;
    Box display, data;
    DeepImage band_a, band_b, value;  // the operands' bands and (for flatten) this node's

    void read(int y0, int y1, DeepImage& out) {
        if (op == Op::File) return reader->read_rows(y0, y1, out);
        a->read(y0, y1, band_a);
        if (op == Op::Tidy) {
            out = comp::tidy(band_a);
            return;
        }
        b->read(y0, y1, band_b);
        out = op == Op::Merge ? deep_merge(band_a, band_b) : deep_holdout(band_a, band_b);
    }
    void flatten(Image& out) {
        const Box& rows = out.data();
        if (op == Op::Merge) {  // the merged runs composited as they are found
            a->read(rows.y0, rows.y1, band_a);
            b->read(rows.y0, rows.y1, band_b);
            return flatten_merge_into(band_a, band_b, out);
        }
        read(rows.y0, rows.y1, value);
        flatten_into(value, out);
    }
    void files(std::vector<const DeepReader*>& out) const {
        if (reader) out.push_back(reader.get());
        if (a) a->files(out);
        if (b) b->files(out);
    }
    std::size_t bytes() const {
        auto held = [](const DeepImage& d) {
            return d.all_samples().capacity() * sizeof(DeepSample) + d.offsets().capacity() * sizeof(std::uint64_t);
        };
        std::size_t n = held(band_a) + held(band_b) + held(value) + (reader ? std::size_t(data.area()) * 4 : 0);
        return n + (a ? a->bytes() : 0) + (b ? b->bytes() : 0);
    }
};

DeepBands::DeepBands(std::unique_ptr<Node> node) : node_(std::move(node)) {}
DeepBands::DeepBands(DeepBands&&) noexcept = default;
DeepBands& DeepBands::operator=(DeepBands&&) noexcept = default;
DeepBands::~DeepBands() = default;

DeepBands DeepBands::file(const std::string& path) {
    auto n = std::make_unique<Node>();
    n->reader = std::make_unique<DeepReader>(path);
    n->display = n->reader->display();
    n->data = n->reader->data();
    return DeepBands(std::move(n));
}

namespace {

// The display windows must agree, as for the whole-image operations; the error names both
// operands' first files.
void require_same_display(const DeepBands& a, const DeepBands& b, const char* what) {
    if (a.display() == b.display()) return;
    const std::string fa = a.files().empty() ? "A" : a.files().front()->path();
    const std::string fb = b.files().empty() ? "B" : b.files().front()->path();
    throw IoError(fb, std::string(what) + ": display window " + to_string(b.display()) + " differs from " + fa +
                          "'s " + to_string(a.display()));
}

}  // namespace

DeepBands DeepBands::merge(DeepBands a, DeepBands b) {
    require_same_display(a, b, "deep merge");
    auto n = std::make_unique<Node>();
    n->op = Node::Op::Merge;
    n->display = a.display();
    n->data = hull(a.data(), b.data());
    n->a = std::move(a.node_);
    n->b = std::move(b.node_);
    return DeepBands(std::move(n));
}

DeepBands DeepBands::holdout(DeepBands a, DeepBands b) {
    require_same_display(a, b, "deep holdout");
    auto n = std::make_unique<Node>();
    n->op = Node::Op::Holdout;
    n->display = a.display();
    n->data = a.data();
    n->a = std::move(a.node_);
    n->b = std::move(b.node_);
    return DeepBands(std::move(n));
}

DeepBands DeepBands::tidy(DeepBands a) {
    auto n = std::make_unique<Node>();
    n->op = Node::Op::Tidy;
    n->display = a.display();
    n->data = a.data();
    n->a = std::move(a.node_);
    return DeepBands(std::move(n));
}

const Box& DeepBands::display() const { return node_->display; }
const Box& DeepBands::data() const { return node_->data; }
void DeepBands::read(int y0, int y1, DeepImage& band) { node_->read(y0, y1, band); }
void DeepBands::flatten(Image& out) { node_->flatten(out); }

std::vector<const DeepReader*> DeepBands::files() const {
    std::vector<const DeepReader*> out;
    node_->files(out);
    return out;
}

DeepFlattenSource::DeepFlattenSource(DeepBands bands) : bands_(std::move(bands)) {}

std::size_t DeepBands::resident_bytes() const { return node_->bytes(); }
std::size_t DeepFlattenSource::resident_bytes() const { return bands_.resident_bytes(); }

ReadReport DeepFlattenSource::report() const {
    ReadReport r;
    for (const DeepReader* f : bands_.files()) {
        const ReadReport one = f->report();
        if (r.channels.empty()) r = one;
        else r.nonfinite += one.nonfinite;
        if (one.data_type == "float") r.data_type = one.data_type;
    }
    return r;
}

// The streaming loop is comp::stream's, as for every other band-by-band job: the flattened
// bands are the one input of a Graph, and the sink deflates a band while the next is read.
void merge_flatten_files(const std::vector<std::string>& inputs, const std::string& output,
                         const WriteOptions& options) {
    if (inputs.empty()) throw Error("merge_flatten_files: no inputs");
    DeepBands all = DeepBands::file(inputs.front());
    for (std::size_t i = 1; i < inputs.size(); ++i) all = DeepBands::merge(std::move(all), DeepBands::file(inputs[i]));
    DeepFlattenSource source(std::move(all));
    Image band(source.display(), Box{}, Init::Uninitialized);
    Graph graph;
    const NodeId flat = graph.input_band(band, source.data(), "flatten");
    std::unique_ptr<BandSink> sink = open_band_sink(output, source.display(), source.data(), options);
    stream(graph, flat, {{&source, &band}}, *sink);
}

}  // namespace comp
