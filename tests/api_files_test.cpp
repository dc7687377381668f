// The C++ API on real files: two images written to disk (EXR and PNG), read back with
// comp::read, composited with each of the sixteen operations, written and read again.
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "comp/composite.h"
#include "comp/io.h"
#include "support/compare.h"
#include "support/files.h"
#include "support/images.h"

namespace {

namespace fs = std::filesystem;
using comp::Box;
using comp::Image;
using comp::test::Alpha;
using comp::test::same_bits;

Image layer(unsigned seed, Box data) {
    std::mt19937 rng(seed);
    return comp::test::random_image(rng, Box{0, 0, 48, 32}, data, {.alpha = Alpha::ZeroOrOne, .edge = 0.2f});
}

TEST(ApiFiles, SixteenOperationsOnTwoRealFiles) {
    const comp::test::TempDir tmp("comp_api");
    const fs::path& dir = tmp.path();
    comp::WriteOptions f32;
    f32.data_type = "float";
    comp::write(layer(1, {0, 0, 40, 32}), (dir / "a.exr").string(), f32);
    comp::write(layer(2, {10, 4, 48, 30}), (dir / "b.exr").string(), f32);
    const Image a = comp::read((dir / "a.exr").string()), b = comp::read((dir / "b.exr").string());
    EXPECT_EQ(a.data(), (Box{0, 0, 40, 32}));
    EXPECT_EQ(b.data(), (Box{10, 4, 48, 30}));

    int written = 0;
    auto check = [&](const std::string& name, const Image& result) {
        const std::string path = (dir / (name + ".exr")).string();
        comp::write(result, path, f32);
        const Image back = comp::read(path);
        if (result.empty()) {
            // An empty result is stored as one transparent pixel (EXR needs a data window).
            EXPECT_EQ(back.at(0, 0), (comp::Pixel{0, 0, 0, 0})) << name;
        } else {
            EXPECT_TRUE(same_bits(back, result)) << name << ": float EXR round trip is exact";
        }
        ++written;
    };
    for (const auto& row : comp::binary_ops()) check(std::string(row.name), comp::composite(row.op, a, b));
    check("darken", comp::darken(a, 0.8f));
    check("dissolve", comp::dissolve(a, 0.3f));
    check("opaque", comp::opaque(a, 0.5f));
    EXPECT_EQ(written, 16);

    // The results are the operators': spot-check three against their formulas.
    const comp::Pixel pa = a.at(20, 10), pb = b.at(20, 10);
    const comp::Pixel over = comp::over(a, b).at(20, 10), in = comp::in(a, b).at(20, 10);
    for (int k = 0; k < 4; ++k) {
        EXPECT_EQ(over[std::size_t(k)], pa[std::size_t(k)] + (1.f - pa[3]) * pb[std::size_t(k)]);
        EXPECT_EQ(in[std::size_t(k)], pb[3] * pa[std::size_t(k)]);
    }
    EXPECT_EQ(comp::xor_(a, b).data(), (Box{0, 0, 48, 32})) << "xor covers the union";

    // And through 8-bit PNG files (unassociated, sRGB): over of the PNGs equals over of what
    // comp reads back from them.
    comp::write(a, (dir / "a.png").string());
    comp::write(b, (dir / "b.png").string());
    const Image ap = comp::read((dir / "a.png").string()), bp = comp::read((dir / "b.png").string());
    comp::write(comp::over(ap, bp), (dir / "over.png").string());
    const Image op = comp::read((dir / "over.png").string());
    EXPECT_EQ(op.display(), (Box{0, 0, 48, 32}));
    const comp::Pixel want = comp::over(ap, bp).at(20, 10), got = op.at(20, 10);
    EXPECT_NEAR(got[3], want[3], 0.5f / 255.f + 1e-6f);
}

}  // namespace
