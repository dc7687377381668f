// Streaming evaluation: band by band equals whole-image evaluation, and files round trip.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <random>
#include <set>
#include <thread>

#include "comp/error.h"
#include "comp/graph.h"
#include "comp/io.h"
#include "comp/stream.h"
#include "support/compare.h"
#include "support/files.h"
#include "support/images.h"

namespace {

using comp::Box;
using comp::Image;
using comp::test::CollectSink;
using comp::test::random_image;
using comp::test::same_bits;
using comp::test::TempDir;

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
    CollectSink sink(frame, g.extent(root));
    for (int rows : {1, 7, 32, 1000}) {
        sink.writes = 0;
        const comp::StreamStats s = comp::stream(g, root, {{&sa, &ba}, {&sb, &bb}}, sink, {}, rows);
        EXPECT_TRUE(sink.committed);
        EXPECT_EQ(s.bands, (ref.data().height() + rows - 1) / rows);
        EXPECT_EQ(sink.writes, s.bands);
        ASSERT_TRUE(same_bits(sink.image, ref)) << "band rows " << rows;
    }
}

// A sink that may be fed from the band loop's writer thread (BandSink::writes_in_background):
// it records the thread of every call and whether two calls ever overlapped, and can fail at
// a given band.
class BackgroundSink : public CollectSink {
  public:
    using CollectSink::CollectSink;
    void write(const Image& band) override {
        enter();
        if (writes == fail_at) {
            leave();
            throw comp::IoError("sink.exr", "no space left on device");
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(2));  // long enough to overlap the next band
        CollectSink::write(band);
        leave();
    }
    void commit() override {
        enter();
        CollectSink::commit();
        leave();
    }
    bool writes_in_background() const override { return true; }
    std::set<std::thread::id> threads;
    bool overlapped = false;
    int fail_at = -1;

  private:
    void enter() {
        overlapped = overlapped || busy_.exchange(true);
        threads.insert(std::this_thread::get_id());
    }
    void leave() { busy_ = false; }
    std::atomic<bool> busy_{false};
};

// A source that fails at its `fail_at`-th band.
class FailingSource : public comp::ImageSource {
  public:
    FailingSource(Image image, int fail_at) : comp::ImageSource(std::move(image)), fail_at_(fail_at) {}
    void read(Image& band) override {
        if (reads_++ == fail_at_) throw comp::IoError("in.exr", "cannot decode EXR chunk at y=42");
        comp::ImageSource::read(band);
    }

  private:
    int fail_at_, reads_ = 0;
};

// Writing overlaps the next band: every call on one thread (not the caller's), in order, one at
// a time, commit included; the pixels are those of a serial run. With one thread asked for,
// the caller's thread makes every call.
TEST(Stream, ABackgroundSinkGetsEveryBandInOrderOnOneThread) {
    std::mt19937 rng(5);
    const Box frame{0, 0, 97, 130};
    const Image a = random_image(rng, frame, frame), b = random_image(rng, frame, {3, 9, 90, 130});
    comp::ImageSource sa(a), sb(b);
    Image ba(frame, Box{}), bb(frame, Box{});
    comp::Graph g;
    const comp::NodeId root = g.binary(comp::BinaryOp::Over, g.input_band(ba, sa.data(), "a"), g.input_band(bb, sb.data(), "b"));
    CollectSink serial(frame, g.extent(root));
    comp::stream(g, root, {{&sa, &ba}, {&sb, &bb}}, serial, {}, 8);
    for (const int threads : {0, 1}) {
        SCOPED_TRACE(threads ? "one thread" : "all threads");
        BackgroundSink sink(frame, g.extent(root));
        comp::EvalOptions options;
        options.threads = threads;
        const comp::StreamStats st = comp::stream(g, root, {{&sa, &ba}, {&sb, &bb}}, sink, options, 8);
        EXPECT_TRUE(sink.committed);
        EXPECT_EQ(sink.writes, st.bands);
        EXPECT_FALSE(sink.overlapped);
        ASSERT_EQ(sink.threads.size(), 1u);
        if (threads == 1) {
            EXPECT_FALSE(st.write_overlapped);
        }
        if (threads == 0 && std::thread::hardware_concurrency() > 1) {
            EXPECT_TRUE(st.write_overlapped);
        }
        EXPECT_EQ(*sink.threads.begin() != std::this_thread::get_id(), st.write_overlapped);
        ASSERT_TRUE(same_bits(sink.image, serial.image));
    }
}

// A sink that fails mid-way stops the loop with its error, uncommitted; so does a source that
// fails while the writer holds a band. Neither hangs nor leaves a thread behind.
TEST(Stream, AnErrorOnEitherSideOfTheWriterThreadStopsTheLoopUncommitted) {
    std::mt19937 rng(6);
    const Box frame{0, 0, 64, 120};
    const Image a = random_image(rng, frame, frame);
    Image ba(frame, Box{});
    for (const bool sink_fails : {true, false}) {
        SCOPED_TRACE(sink_fails ? "the sink fails" : "the source fails");
        FailingSource source(a, sink_fails ? -1 : 6);
        comp::Graph g;
        const comp::NodeId root = g.unary(comp::UnaryOp::Opaque, g.input_band(ba, source.data(), "a"), 1.f);
        BackgroundSink sink(frame, frame);
        if (sink_fails) sink.fail_at = 4;
        try {
            comp::stream(g, root, {{&source, &ba}}, sink, {}, 8);
            ADD_FAILURE() << "no error";
        } catch (const comp::IoError& e) {
            EXPECT_NE(std::string(e.what()).find(sink_fails ? "no space left" : "cannot decode"), std::string::npos) << e.what();
        }
        EXPECT_FALSE(sink.committed);
        EXPECT_LE(sink.writes, sink_fails ? 4 : 6);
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
