// Test images (images.h). The order of draws is part of each rule: changing it changes the
// data of every test that uses the rule.
#include "support/images.h"

#include <limits>

namespace comp::test {

const std::array<float, 8>& hostile_values() {
    static const std::array<float, 8> values = {0.f, 1.f, std::numeric_limits<float>::denorm_min(), 1e-30f, 1.5f,
                                                -0.25f, std::numeric_limits<float>::infinity(),
                                                std::numeric_limits<float>::quiet_NaN()};
    return values;
}

namespace {

float draw_alpha(std::mt19937& rng, const RandomPixels& o) {
    std::uniform_real_distribution<float> u(0.f, 1.f);
    switch (o.alpha) {
        case Alpha::Uniform: return u(rng);
        case Alpha::ZeroThenOne: {
            float a = u(rng);
            if (u(rng) < o.edge) a = 0.f;
            if (u(rng) < o.edge) a = 1.f;
            return a;
        }
        case Alpha::ZeroOrOne: return u(rng) < o.edge ? (u(rng) < 0.5f ? 0.f : 1.f) : u(rng);
        case Alpha::Quarters: {
            const int k = std::uniform_int_distribution<int>(0, 3)(rng);
            return k == 0 ? 0.f : k == 1 ? 1.f : u(rng);
        }
    }
    return 0.f;
}

Pixel draw_pixel(std::mt19937& rng, const RandomPixels& o) {
    std::uniform_real_distribution<float> u(0.f, 1.f);
    if (o.hostile > 0.f) {
        Pixel p;
        for (float& c : p) c = u(rng) < o.hostile ? hostile_values()[rng() % 8] : u(rng);
        return p;
    }
    const float a = draw_alpha(rng, o);
    // A braced list is evaluated left to right: red, green, blue draw in that order.
    return {u(rng) * a * o.red_gain, u(rng) * a, u(rng) * a, a};
}

}  // namespace

Image random_image(std::mt19937& rng, const Box& display, const Box& data, const RandomPixels& pixels) {
    Image img(display, data);
    for (int y = data.y0; y < data.y1; ++y)
        for (int x = data.x0; x < data.x1; ++x) img.set(x, y, draw_pixel(rng, pixels));
    return img;
}

Image solid_image(const Box& display, const Box& data, const Pixel& pixel) {
    Image img(display, data);
    for (int y = data.y0; y < data.y1; ++y)
        for (int x = data.x0; x < data.x1; ++x) img.set(x, y, pixel);
    return img;
}

Image solid_image(int width, int height, const Pixel& pixel) {
    const Box frame{0, 0, width, height};
    return solid_image(frame, frame, pixel);
}

}  // namespace comp::test
