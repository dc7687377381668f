// Streaming evaluation: band by band equals whole-image evaluation, and files round trip.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <random>

#include "comp/graph.h"
#include "comp/io.h"
#include "comp/stream.h"
#include "support/compare.h"
#include "support/files.h"
#include "support/images.h"

namespace {

using comp::Box;
using comp::Image;
using comp::test::random_image;
using comp::test::same_bits;
using comp::test::TempDir;

// A sink that keeps what it is given, to compare.
class MemorySink : public comp::BandSink {
  public:
    explicit MemorySink(Image& out) : out_(out) {}
    void write(const Image& band) override {
        for (int y = band.data().y0; y < band.data().y1; ++y)
            std::memcpy(out_.pixel(band.data().x0, y), band.row(y), std::size_t(band.data().width()) * 16);
        ++writes;
    }
    void commit() override { committed = true; }
    int writes = 0;
    bool committed = false;

  private:
    Image& out_;
};

TEST(Stream, BandsEqualWholeImageEvaluation) {
    std::mt19937 rng(3);
    const Box frame{0, 0, 123, 150};
    const Image a = random_image(rng, frame, {10, 0, 123, 100}), b = random_image(rng, frame, {0, 37, 80, 150});
    comp::Graph whole;
    const comp::NodeId wr = whole.binary(comp::BinaryOp::Xor, whole.input(a), whole.input(b));
    const Image ref = whole.evaluate(wr);

    comp::ImageSource sa(a), sb(b);
    Image ba(frame, Box{}), bb(frame, Box{});  // band buffers: the frame, rows set per band
    comp::Graph g;
    const comp::NodeId root =
        g.binary(comp::BinaryOp::Xor, g.input_band(ba, sa.data(), "a"), g.input_band(bb, sb.data(), "b"));
    Image out(frame, g.extent(root));
    MemorySink sink(out);
    for (int rows : {1, 7, 32, 1000}) {
        sink.writes = 0;
        const comp::StreamStats s = comp::stream(g, root, {{&sa, &ba}, {&sb, &bb}}, sink, {}, rows);
        EXPECT_TRUE(sink.committed);
        EXPECT_EQ(s.bands, (ref.data().height() + rows - 1) / rows);
        EXPECT_EQ(sink.writes, s.bands);
        ASSERT_TRUE(same_bits(out, ref)) << "band rows " << rows;
    }
}

TEST(Stream, FilesThroughSourcesAndSinks) {
    std::mt19937 rng(4);
    const Box frame{0, 0, 64, 48};
    const TempDir tmp("comp_stream");
    const std::filesystem::path& dir = tmp.path();
    const Image a = random_image(rng, frame, {0, 0, 64, 30}), b = random_image(rng, frame, {5, 10, 60, 48});
    comp::WriteOptions f32;
    f32.data_type = "float";
    comp::write(a, (dir / "a.exr").string(), f32);
    comp::write(b, (dir / "b.exr").string(), f32);

    auto sa = comp::open_band_source((dir / "a.exr").string()), sb = comp::open_band_source((dir / "b.exr").string());
    Image ba(sa->display(), Box{}), bb(sb->display(), Box{});
    comp::Graph g;
    const comp::NodeId root =
        g.binary(comp::BinaryOp::Over, g.input_band(ba, sa->data(), "a"), g.input_band(bb, sb->data(), "b"));
    auto sink = comp::open_band_sink((dir / "out.exr").string(), g.display(), g.extent(root), f32);
    comp::stream(g, root, {{sa.get(), &ba}, {sb.get(), &bb}}, *sink, {}, 8);

    const Image got = comp::read((dir / "out.exr").string());
    comp::Graph w;
    const Image want = w.evaluate(w.binary(comp::BinaryOp::Over, w.input(a), w.input(b)));
    EXPECT_TRUE(same_bits(got, want));
}

TEST(Stream, AnUncommittedSinkLeavesNoFile) {
    const TempDir tmp("comp_stream_nc");
    const std::filesystem::path& dir = tmp.path();
    {
        auto sink = comp::open_band_sink((dir / "never.exr").string(), Box{0, 0, 4, 4}, Box{0, 0, 4, 4});
        Image band(Box{0, 0, 4, 4}, Box{0, 0, 4, 2});
        sink->write(band);
    }
    EXPECT_TRUE(std::filesystem::is_empty(dir));
}

}  // namespace
