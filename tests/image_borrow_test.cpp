// comp::Image over caller-owned memory (Image::borrow with a row stride): padded rows, a
// window into a larger buffer and a bottom-up buffer read, composite, write and copy as the
// same pixels in comp's own contiguous images do, bit for bit, and nothing outside the
// window is ever read or written.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

#include "comp/error.h"
#include "comp/graph.h"
#include "comp/io.h"
#include "support/compare.h"
#include "support/files.h"
#include "support/images.h"

namespace {

using comp::Box;
using comp::Image;
using comp::test::same_bits;

// A caller's buffer: `stride_pixels` pixels a row (at least the window's width), the
// window's pixels at column `left`, every other float a sentinel NaN payload that a stray
// read would spread and a stray write would overwrite.
struct CallerBuffer {
    static constexpr std::uint32_t sentinel_bits = 0x7fc0beef;
    int rows, stride_pixels, left;
    std::vector<float> storage;
    float* base;  // 64-byte aligned start

    CallerBuffer(int rows_, int stride_pixels_, int left_)
        : rows(rows_), stride_pixels(stride_pixels_), left(left_),
          storage(std::size_t(rows_) * stride_pixels_ * 4 + 16) {
        base = storage.data() + (64 - reinterpret_cast<std::uintptr_t>(storage.data()) % 64) % 64 / 4;
        float s;
        std::memcpy(&s, &sentinel_bits, 4);
        std::fill(storage.begin(), storage.end(), s);
    }
    // The first pixel of buffer row r (counted from the buffer's start) inside the window.
    float* at(int r) { return base + (std::size_t(r) * stride_pixels + left) * 4; }
    std::ptrdiff_t stride_bytes() const { return std::ptrdiff_t(stride_pixels) * 16; }
    // How many floats outside the window are no longer the sentinel.
    int sentinels_changed(int width) const {
        int changed = 0;
        for (int r = 0; r < rows; ++r)
            for (int x = 0; x < stride_pixels * 4; ++x) {
                if (x >= left * 4 && x < (left + width) * 4) continue;
                std::uint32_t bits;
                std::memcpy(&bits, base + std::size_t(r) * stride_pixels * 4 + x, 4);
                changed += bits != sentinel_bits;
            }
        return changed;
    }
};

// Copies `image` into the caller buffer: top to bottom, or bottom-up (the image's top row
// is the buffer's last).
void fill(CallerBuffer& buf, const Image& image, bool bottom_up) {
    const Box d = image.data();
    for (int y = d.y0; y < d.y1; ++y) {
        const int r = bottom_up ? buf.rows - 1 - (y - d.y0) : y - d.y0;
        std::memcpy(buf.at(r), image.row(y), std::size_t(d.width()) * 16);
    }
}

Image borrow(CallerBuffer& buf, const Image& like, bool bottom_up) {
    float* top = bottom_up ? buf.at(buf.rows - 1) : buf.at(0);
    return Image::borrow(like.display(), like.data(), top, bottom_up ? -buf.stride_bytes() : buf.stride_bytes(),
                         nullptr);
}

class Borrowed : public ::testing::TestWithParam<bool> {};  // true: a bottom-up buffer

TEST_P(Borrowed, ReadsTheSamePixelsAsAContiguousImage) {
    std::mt19937 rng(7);
    const Box frame{0, 0, 40, 30}, data{3, 2, 37, 29};
    const Image a = comp::test::random_image(rng, frame, data);
    CallerBuffer buf(data.height(), 51, 5);
    fill(buf, a, GetParam());
    const Image wrapped = borrow(buf, a, GetParam());
    EXPECT_FALSE(wrapped.contiguous());
    EXPECT_EQ(wrapped.row_stride(), (GetParam() ? -51 : 51) * 4);
    EXPECT_TRUE(same_bits(wrapped, a));
    for (int y = data.y0; y < data.y1; ++y)
        for (int x = data.x0; x < data.x1; ++x) ASSERT_EQ(wrapped.at(x, y), a.at(x, y)) << x << "," << y;
    const Image copy = wrapped;  // a copy owns its pixels, rows contiguous
    EXPECT_TRUE(copy.contiguous());
    EXPECT_TRUE(same_bits(copy, a));
}

TEST_P(Borrowed, CompositesBitForBitAsContiguousImages) {
    std::mt19937 rng(11);
    const Box frame{0, 0, 300, 40};
    const Image a = comp::test::random_image(rng, frame, Box{10, 3, 290, 37});
    const Image b = comp::test::random_image(rng, frame, frame);
    CallerBuffer ba(a.data().height(), a.data().width() + 13, 7), bb(b.data().height(), b.data().width() + 4, 0);
    fill(ba, a, GetParam());
    fill(bb, b, GetParam());
    const Image wa = borrow(ba, a, GetParam()), wb = borrow(bb, b, GetParam());

    auto over = [](const Image& x, const Image& y, int span) {
        comp::Graph g;
        const comp::NodeId root = g.binary(comp::BinaryOp::Over, g.input(x), g.unary(comp::UnaryOp::Darken, g.input(y), 0.8f));
        comp::EvalOptions o;
        o.span_pixels = span;
        return g.evaluate(root, o);
    };
    for (int span : {0, 7}) EXPECT_TRUE(same_bits(over(wa, wb, span), over(a, b, span))) << "span " << span;
    EXPECT_EQ(ba.sentinels_changed(a.data().width()), 0);
    EXPECT_EQ(bb.sentinels_changed(b.data().width()), 0);
}

TEST_P(Borrowed, EvaluatesIntoTheCallersMemoryAndOnlyItsWindow) {
    std::mt19937 rng(13);
    const Box frame{0, 0, 64, 20};
    const Image a = comp::test::random_image(rng, frame, frame), b = comp::test::random_image(rng, frame, frame);
    comp::Graph g;
    const comp::NodeId root = g.binary(comp::BinaryOp::Atop, g.input(a), g.input(b));
    const Image expected = g.evaluate(root);

    CallerBuffer out(frame.height(), 70, 3);
    Image target = borrow(out, expected, GetParam());
    g.evaluate_into(root, target);
    EXPECT_TRUE(same_bits(target, expected));
    EXPECT_EQ(out.sentinels_changed(frame.width()), 0);
    // The caller's memory holds the result, in the caller's row order.
    const int last = frame.height() - 1;
    EXPECT_EQ(std::memcmp(out.at(GetParam() ? last : 0), expected.row(0), std::size_t(frame.width()) * 16), 0);
}

TEST_P(Borrowed, WritesTheSameFilesAsAContiguousImage) {
    std::mt19937 rng(17);
    const Box frame{0, 0, 33, 21};
    const Image a = comp::test::random_image(rng, frame, Box{2, 1, 31, 20});
    CallerBuffer buf(a.data().height(), 40, 4);
    fill(buf, a, GetParam());
    const Image wrapped = borrow(buf, a, GetParam());
    comp::test::TempDir dir("comp-borrow-");
    for (const char* ext : {"exr", "png", "tif"}) {
        SCOPED_TRACE(ext);
        comp::WriteOptions w;
        if (std::string(ext) == "exr") w.data_type = "float";
        comp::write(wrapped, dir.file(std::string("wrapped.") + ext), w);
        comp::write(a, dir.file(std::string("own.") + ext), w);
        EXPECT_TRUE(same_bits(comp::read(dir.file(std::string("wrapped.") + ext)),
                              comp::read(dir.file(std::string("own.") + ext))));
    }
}

INSTANTIATE_TEST_SUITE_P(RowOrder, Borrowed, ::testing::Values(false, true),
                         [](const ::testing::TestParamInfo<bool>& p) { return p.param ? "BottomUp" : "TopDown"; });

TEST(Borrow, ANewDataWindowNeverWritesTheCallersBuffer) {
    CallerBuffer buf(8, 20, 2);
    Image wrapped = Image::borrow(Box{0, 0, 16, 8}, Box{0, 0, 16, 8}, buf.at(0), buf.stride_bytes(), nullptr);
    wrapped.reset_data_window(Box{0, 0, 4, 4});  // smaller: would fit, but the layout differs
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) wrapped.set(x, y, {1.f, 1.f, 1.f, 1.f});
    EXPECT_TRUE(wrapped.contiguous());
    EXPECT_EQ(buf.sentinels_changed(0), 0);  // width 0: every float of the buffer is checked
}

TEST(Borrow, RefusesStridesThatCannotHoldARowOfRgbaPixels) {
    CallerBuffer buf(4, 10, 0);
    const Box d{0, 0, 8, 4};
    auto message = [&](std::ptrdiff_t stride) {
        try {
            (void)Image::borrow(d, d, buf.at(0), stride, nullptr);
        } catch (const comp::Error& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message(8 * 16 - 16).find("at least a row"), std::string::npos);   // rows would overlap
    EXPECT_NE(message(-8 * 16 + 16).find("at least a row"), std::string::npos);  // also bottom-up
    EXPECT_NE(message(8 * 16 + 4).find("multiple of 16"), std::string::npos);    // pixels misaligned
    EXPECT_NE(message(0).find("row stride of 0"), std::string::npos);
    EXPECT_EQ(message(8 * 16), "no error");
    EXPECT_EQ(message(-8 * 16), "no error");
}

}  // namespace
