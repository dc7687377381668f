// Streaming evaluation: band by band equals whole-image evaluation, and files round trip.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <random>

#include <unistd.h>

#include "comp/graph.h"
#include "comp/io.h"
#include "comp/stream.h"

namespace {

using comp::Box;
using comp::Image;

Image random_image(std::mt19937& rng, Box display, Box data) {
    Image img(display, data);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    for (std::size_t i = 0; i < img.pixel_count(); ++i) {
        const float a = u(rng);
        float* p = img.pixels() + 4 * i;
        p[0] = u(rng) * a, p[1] = u(rng) * a, p[2] = u(rng) * a, p[3] = a;
    }
    return img;
}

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
        ASSERT_EQ(std::memcmp(out.pixels(), ref.pixels(), ref.pixel_count() * 16), 0) << "band rows " << rows;
    }
}

TEST(Stream, FilesThroughSourcesAndSinks) {
    std::mt19937 rng(4);
    const Box frame{0, 0, 64, 48};
    const auto dir = std::filesystem::temp_directory_path() / ("comp_stream_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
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
    ASSERT_EQ(got.data(), want.data());
    EXPECT_EQ(std::memcmp(got.pixels(), want.pixels(), want.pixel_count() * 16), 0);
    std::filesystem::remove_all(dir);
}

TEST(Stream, AnUncommittedSinkLeavesNoFile) {
    const auto dir = std::filesystem::temp_directory_path() / ("comp_stream_nc_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    {
        auto sink = comp::open_band_sink((dir / "never.exr").string(), Box{0, 0, 4, 4}, Box{0, 0, 4, 4});
        Image band(Box{0, 0, 4, 4}, Box{0, 0, 4, 2});
        sink->write(band);
    }
    EXPECT_TRUE(std::filesystem::is_empty(dir));
    std::filesystem::remove_all(dir);
}

}  // namespace
