// A render drawn a band of rows at a time (RenderPlan::bands, what a streamed composite
// reads) is the whole render, bit for bit, whatever the band height: every pass, lit and
// shadowed, textured, sorted and order-independent transparency, GL per-fragment state,
// several samples, and the deep pass's flattening.
#include <gtest/gtest.h>

#include <cctype>
#include <cstring>
#include <ostream>
#include <string>

#include "comp/error.h"
#include "comp/raster/render.h"

using namespace comp::raster;

namespace {

std::string scene_path(const std::string& relative) { return std::string(COMP_SOURCE_DIR) + "/examples/" + relative; }

// Draws `plan` in bands of `rows` rows and compares every float (and Z) with draw()'s by its
// bits; returns how many bands were drawn.
int expect_bands_match_whole(const RenderPlan& plan, int rows) {
    const comp::Image whole = plan.draw();
    std::unique_ptr<comp::BandSource> source = plan.bands();
    EXPECT_EQ(source->data(), whole.data());
    EXPECT_EQ(source->display(), whole.display());
    EXPECT_EQ(source->has_depth(), whole.has_depth());
    const comp::Box e = whole.data();
    comp::Image band(whole.display(), comp::Box{});
    int bands = 0;
    for (int y0 = e.y0; y0 < e.y1; y0 += rows, ++bands) {
        band.reset_data_window({e.x0, y0, e.x1, std::min(e.y1, y0 + rows)});
        if (source->has_depth()) band.add_depth();
        source->read(band);
        for (int y = band.data().y0; y < band.data().y1; ++y) {
            const std::size_t row_bytes = std::size_t(e.width()) * 4 * sizeof(float);
            const bool same = std::memcmp(band.pixel(e.x0, y), whole.pixel(e.x0, y), row_bytes) == 0 &&
                              (!whole.has_depth() ||
                               std::memcmp(band.depth_row(y), whole.depth_row(y), std::size_t(e.width()) * sizeof(float)) == 0);
            EXPECT_TRUE(same) << "row " << y << " of a band of " << rows << " rows";
            if (!same) return bands;
        }
    }
    return bands;
}

struct Case {
    const char* scene;
    Pass pass;
    int samples;  // 0: the scene's own
};

// For GoogleTest's messages and CTest's test names: "scenes/shadow.json, color, 0 samples".
void PrintTo(const Case& c, std::ostream* os) {
    *os << c.scene << ", " << pass_name(c.pass) << ", " << c.samples << " samples";
}

class RasterBands : public ::testing::TestWithParam<Case> {};

TEST_P(RasterBands, EveryBandHeightGivesTheWholeRenderBitForBit) {
    const Case c = GetParam();
    auto scene = load_scene(scene_path(c.scene));
    RenderRequest request;
    request.pass = c.pass;
    request.samples = c.samples;
    const RenderPlan plan = comp::raster::plan(*scene, request);
    ASSERT_FALSE(plan.extent().empty());
    // 32 rows: tile rows as draw() has them; 7 and 45: tiles cut where draw()'s are not.
    for (int rows : {32, 7, 45}) EXPECT_GT(expect_bands_match_whole(plan, rows), 1) << rows << " rows";
}

INSTANTIATE_TEST_SUITE_P(
    Scenes, RasterBands,
    ::testing::Values(Case{"scenes/shadow.json", Pass::Color, 0}, Case{"scenes/shadow.json", Pass::Shadow, 0},
                      Case{"scenes/planet.json", Pass::Color, 2}, Case{"scenes/transparent.json", Pass::Color, 0},
                      Case{"04-transparency/order-independent.json", Pass::Color, 2},
                      Case{"scenes/front_to_back.json", Pass::Color, 0}, Case{"scenes/leaf.json", Pass::Color, 0},
                      Case{"scenes/transparent.json", Pass::Matte, 4}, Case{"scenes/shadow.json", Pass::Depth, 2},
                      Case{"04-transparency/order-independent.json", Pass::Deep, 2}, Case{"scenes/shadow.json", Pass::Deep, 0}),
    [](const ::testing::TestParamInfo<Case>& info) {  // e.g. "shadow_color_0"
        std::string name = std::string(info.param.scene);
        name = name.substr(name.rfind('/') + 1);
        name = name.substr(0, name.find('.')) + "_" + std::string(pass_name(info.param.pass)) + "_" +
               std::to_string(info.param.samples);
        for (char& ch : name)
            if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
        return name;
    });

TEST(RasterBandsSource, ABandThatIsNotWholeRowsOfTheExtentIsRefused) {
    auto scene = load_scene(scene_path("scenes/shadow.json"));
    const RenderPlan plan = comp::raster::plan(*scene, {});
    std::unique_ptr<comp::BandSource> source = plan.bands();
    const comp::Box e = plan.extent();
    comp::Image band(plan.display(), {e.x0 + 1, e.y0, e.x1, e.y0 + 4});
    try {
        source->read(band);
        FAIL() << "a band narrower than the extent was drawn";
    } catch (const comp::Error& err) {
        EXPECT_NE(std::string(err.what()).find("whole rows"), std::string::npos) << err.what();
    }
}

TEST(RasterBandsSource, EmptyBandsDrawNothing) {
    auto scene = load_scene(scene_path("scenes/shadow.json"));
    const RenderPlan plan = comp::raster::plan(*scene, {});
    std::unique_ptr<comp::BandSource> source = plan.bands();
    comp::Image band(plan.display(), comp::Box{});
    source->read(band);  // a composite that reads none of the render
    EXPECT_EQ(source->resident_bytes(), 0u) << "no shadow map is made before a band with rows";
}

}  // namespace
