// Z compositing (comp/depth.h): the depth conventions on read, Z through EXR files, zover,
// and zover of two separately rendered depth passes against rendering them together.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "comp/composite.h"
#include "comp/depth.h"
#include "comp/error.h"
#include "comp/io.h"
#include "support/files.h"
#include "support/scenes.h"

namespace {

using comp::Box;
using comp::Image;

constexpr float inf = std::numeric_limits<float>::infinity();

Image with_depth(const Box& display, const Box& data, const comp::Pixel& p, float z) {
    Image img(display, data, comp::Init::Zero, true);
    for (int y = data.y0; y < data.y1; ++y)
        for (int x = data.x0; x < data.x1; ++x) {
            img.set(x, y, p);
            img.depth_row(y)[x - data.x0] = z;
        }
    return img;
}

TEST(ZOver, NearerGoesOverFartherPixelByPixelWithZCarried) {
    const Box frame{0, 0, 8, 4};
    Image a = with_depth(frame, Box{0, 0, 6, 4}, {.5f, 0, 0, .5f}, 5);
    Image b = with_depth(frame, Box{2, 0, 8, 4}, {0, .25f, 0, .5f}, 3);
    a.depth_row(0)[3] = 1;  // one pixel of A in front of B
    Image z = comp::zover(a, b);
    EXPECT_EQ(z.data(), (Box{0, 0, 8, 4}));
    ASSERT_TRUE(z.has_depth());
    // Where both are: B is nearer, except at (3, 0).
    comp::Pixel ba = z.at(4, 1), ab = z.at(3, 0);
    EXPECT_FLOAT_EQ(ba[1], .25f);
    EXPECT_FLOAT_EQ(ba[0], .25f);  // .5 * (1 - .5)
    EXPECT_FLOAT_EQ(ab[0], .5f);
    EXPECT_FLOAT_EQ(ab[1], .125f);
    EXPECT_EQ(z.depth_at(4, 1), 3);
    EXPECT_EQ(z.depth_at(3, 0), 1);
    EXPECT_EQ(z.depth_at(0, 0), 5);  // only A
    EXPECT_EQ(z.depth_at(7, 0), 3);  // only B
}

TEST(ZOver, WhereANearerEverywhereItIsOverBitForBit) {
    const Box frame{0, 0, 5, 3};
    Image a = with_depth(frame, frame, {.3f, .2f, .1f, .7f}, 1), b = with_depth(frame, frame, {.9f, .8f, .7f, .9f}, 2);
    Image z = comp::zover(a, b), o = comp::over(a, b);
    EXPECT_EQ(std::memcmp(z.pixels(), o.pixels(), o.pixel_count() * 16), 0);
    // Ties go to A; NaN is as far as it gets.
    Image t = comp::zover(with_depth(frame, frame, {1, 0, 0, 1}, 2), with_depth(frame, frame, {0, 1, 0, 1}, 2));
    EXPECT_EQ(t.at(0, 0)[0], 1);
    Image n = comp::zover(with_depth(frame, frame, {1, 0, 0, 1}, std::nanf("")), with_depth(frame, frame, {0, 1, 0, 1}, 9));
    EXPECT_EQ(n.at(0, 0)[1], 1);
}

TEST(ZOver, NeedsDepthOnBothAndOneFrame) {
    const Box frame{0, 0, 2, 2};
    Image flat(frame, frame), z = with_depth(frame, frame, {1, 1, 1, 1}, 1);
    try {
        comp::zover(z, flat);
        ADD_FAILURE();
    } catch (const comp::Error& e) {
        EXPECT_NE(std::string(e.what()).find("B has no depth channel"), std::string::npos) << e.what();
    }
    EXPECT_THROW(comp::zover(z, with_depth(Box{0, 0, 4, 4}, frame, {1, 1, 1, 1}, 1)), comp::Error);
}

TEST(ZRead, ConventionsZeroIsInfAndReciprocal) {
    comp::test::TempDir dir("comp-depth");
    const Box frame{0, 0, 3, 1};
    Image img = with_depth(frame, frame, {1, 1, 1, 1}, 0);
    img.depth_row(0)[1] = 4;
    img.depth_row(0)[2] = .5f;
    comp::write(img, dir.file("z.exr"), {.data_type = "float"});
    Image plain = comp::read(dir.file("z.exr"));
    ASSERT_TRUE(plain.has_depth());
    EXPECT_EQ(plain.depth_at(0, 0), 0);
    EXPECT_EQ(plain.depth_at(1, 0), 4);
    Image zi = comp::read(dir.file("z.exr"), {.depth = "zeroisinf"});
    EXPECT_EQ(zi.depth_at(0, 0), inf);
    EXPECT_EQ(zi.depth_at(1, 0), 4);
    Image rz = comp::read(dir.file("z.exr"), {.depth = "1/z"});
    EXPECT_EQ(rz.depth_at(0, 0), inf);
    EXPECT_EQ(rz.depth_at(1, 0), .25f);
    EXPECT_EQ(rz.depth_at(2, 0), 2);
    try {
        comp::read(dir.file("z.exr"), {.depth = "w"});
        ADD_FAILURE();
    } catch (const comp::IoError& e) {
        EXPECT_NE(std::string(e.what()).find("zeroisinf"), std::string::npos) << e.what();
    }
}

// Two opaque spheres that pass through each other, drawn as depth passes one at a time:
// zover of the two has the Z of drawing both at once, away from the silhouettes' edges.
TEST(ZOver, OfSeparateDepthPassesIsTheDepthOfRenderingTogether) {
    const std::string json = R"({"image": {"width": 64, "height": 48}, "samples": 4,
        "camera": {"perspective": {"fovy": 40, "near": 1, "far": 50}, "lookat": {"eye": [0, 0, 10], "at": [0, 0, 0], "up": [0, 1, 0]}},
        "objects": [
          {"name": "P", "type": "sphere", "lit": false, "color": [1, 0, 0, 1], "transform": [{"translate": [-0.6, 0, 0]}, {"scale": 1.5}]},
          {"name": "Q", "type": "sphere", "lit": false, "color": [0, 1, 0, 1], "transform": [{"translate": [0.6, 0.2, 0.3]}, {"scale": 1.5}]}]})";
    using comp::raster::Pass;
    Image p = comp::test::render_text(json, {.pass = Pass::Depth, .objects = {"P"}});
    Image q = comp::test::render_text(json, {.pass = Pass::Depth, .objects = {"Q"}});
    Image both = comp::test::render_text(json, {.pass = Pass::Depth});
    // zover needs one data window's worth of frame: each render's frame is the image.
    Image z = comp::zover(p, q);
    int compared = 0;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) {
            if (z.at(x, y)[3] != 1 || both.at(x, y)[3] != 1) continue;  // an edge, or nothing
            EXPECT_NEAR(z.depth_at(x, y), both.depth_at(x, y), 1e-5f * both.depth_at(x, y)) << x << "," << y;
            ++compared;
        }
    EXPECT_GT(compared, 300);
    // Z is the eye distance along the view axis: the nearest point of P is 10 - 1.5 away.
    float nearest = inf;
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) nearest = std::min(nearest, p.depth_at(x, y));
    EXPECT_NEAR(nearest, 8.5f, 0.05f);
}

}  // namespace
