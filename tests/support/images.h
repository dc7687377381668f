// Test images: seeded random images (premultiplied, or hostile with NaN, Inf and denormals)
// and solid ones. An image depends only on the generator's state and the options, so a
// test that prints its seed can be reproduced.
#pragma once

#include <array>
#include <cstring>
#include <random>

#include "comp/image.h"
#include "comp/stream.h"

namespace comp::test {

// How random_image draws alpha. Each rule is its own fixed sequence of draws (tests keep
// the rule their data was made with); they differ in how often alpha is exactly 0 or 1.
enum class Alpha {
    Uniform,      // uniform in [0, 1)
    ZeroThenOne,  // uniform; then 0 with chance `edge`; then 1 with chance `edge`
    ZeroOrOne,    // with chance `edge` 0 or 1 at even odds, else uniform
    Quarters,     // 0, 1 or uniform with chances 1/4, 1/4, 1/2
};

struct RandomPixels {
    Alpha alpha = Alpha::Uniform;
    float edge = 0.1f;     // the chance that ZeroThenOne and ZeroOrOne use
    float red_gain = 1.f;  // red is uniform * alpha * red_gain: above 1 it can exceed alpha (emissive)
    // Above 0: hostile pixels instead. Each channel is drawn on its own (not premultiplied):
    // with this chance one of hostile_values(), else uniform in [0, 1).
    float hostile = 0.f;
};

// NaN, +Inf, the smallest denormal, 1e-30, 0, 1, alpha above 1 (1.5) and negative colour (-0.25).
const std::array<float, 8>& hostile_values();

// An image of `display` whose `data` window is filled pixel by pixel, row by row.
Image random_image(std::mt19937& rng, const Box& display, const Box& data, const RandomPixels& pixels = {});

// Every pixel of the data window is `pixel`.
Image solid_image(const Box& display, const Box& data, const Pixel& pixel);
Image solid_image(int width, int height, const Pixel& pixel);

// A band sink that keeps the bands in one image (whose data window holds every band), to
// compare streaming with evaluate(), and counts the calls.
class CollectSink : public comp::BandSink {
  public:
    CollectSink(const Box& display, const Box& data) : image(display, data) {}
    void write(const Image& band) override {
        for (int y = band.data().y0; y < band.data().y1; ++y)
            std::memcpy(image.pixel(band.data().x0, y), band.row(y), std::size_t(band.data().width()) * 16);
        ++writes;
    }
    void commit() override { committed = true; }
    Image image;
    int writes = 0;
    bool committed = false;
};

}  // namespace comp::test
