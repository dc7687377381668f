// Scene files: what parses, and the messages bad scenes give (JSON path + problem + a
// did-you-mean for unknown names and keys).
#include <gtest/gtest.h>

#include <string>

#include "comp/error.h"
#include "comp/raster/render.h"
#include "raster/scene.h"  // private: checks the parsed scene model itself (defaults, materials, meshes)
#include "support/files.h"

using namespace comp::raster;

namespace {

std::string error_of(const std::string& json) {
    try {
        parse_scene(json, "scene.json");
    } catch (const comp::Error& e) {
        return e.what();
    }
    return "(no error)";
}

const char* three_objects = R"({"objects": [
    {"type": "quad"}, {"type": "cube"}, {"type": "sphere", "material": "rubyy"}]})";

}  // namespace

TEST(RasterScene, UnknownMaterialNamesItsPathAndSuggests) {
    EXPECT_EQ(error_of(three_objects), "scene.json: objects[2].material: unknown material 'rubyy' (did you mean 'ruby'?)");
}

TEST(RasterScene, UnknownKeysAreErrorsWithSuggestions) {
    EXPECT_EQ(error_of(R"({"objects": [{"type": "quad", "colr": [1, 0, 0]}]})"),
              "scene.json: objects[0].colr: unknown key 'colr' (did you mean 'color'?)");
    EXPECT_EQ(error_of(R"({"objects": [], "camra": {}})"), "scene.json: camra: unknown key 'camra' (did you mean 'camera'?)");
    EXPECT_EQ(error_of(R"({"objects": [], "camera": {"perspective": {"fov": 40}}})"),
              "scene.json: camera.perspective.fov: unknown key 'fov' (did you mean 'fovy'?)");
    EXPECT_EQ(error_of(R"({"objects": [{"type": "quad", "texture": {"checker": {}, "wrap": "clamp"}}]})"),
              "scene.json: objects[0].texture.wrap: unknown value 'clamp'; expected one of repeat, clamp_to_edge, clamp_to_border");
    EXPECT_EQ(error_of(R"({"objects": [{"type": "qaud"}]})"),
              "scene.json: objects[0].type: unknown object type 'qaud' (did you mean 'quad'?)");
}

TEST(RasterScene, TypeAndRangeErrors) {
    EXPECT_EQ(error_of(R"({"objects": [{"type": "quad", "alpha": "half"}]})"),
              "scene.json: objects[0].alpha: expected a number, got a string \"half\"");
    EXPECT_EQ(error_of(R"({"objects": [{"type": "quad", "alpha": 1.5}]})"),
              "scene.json: objects[0].alpha: 1.5 is out of range [0, 1]");
    EXPECT_EQ(error_of(R"({"objects": [{"type": "quad", "transform": [{"translate": [1, 2]}]}]})"),
              "scene.json: objects[0].transform[0].translate: expected an array of 3 numbers, got an array [1,2]");
    EXPECT_EQ(error_of(R"({"objects": [{"type": "quad", "transform": [{"rotat": [1, 0, 0, 1]}]}]})"),
              "scene.json: objects[0].transform[0]: unknown transform 'rotat' (did you mean 'rotate'?)");
    EXPECT_EQ(error_of(R"({"lights": [{"type": "spot", "position": [0, 0, 0]}], "objects": []})"),
              "scene.json: lights[0]: a spot light needs 'direction' (where it shines)");
    EXPECT_EQ(error_of(R"({"objects": [{"type": "line2d", "from": [0, 0], "to": [1, 1]}]})"),
              "scene.json: objects[0].type: line2d needs an ortho camera (its width is in pixels)");
    EXPECT_EQ(error_of(R"({"objects": [{"name": "A", "type": "quad"}, {"name": "A", "type": "cube"}]})"),
              "scene.json: objects[1].name: duplicate object name 'A'");
    EXPECT_EQ(error_of(R"({"objects": [{"type": "quad"},]})").rfind("scene.json: (top level): invalid JSON: parse error at line 1", 0), 0u);
}

TEST(RasterScene, UnknownObjectAndLightNamesInARequest) {
    auto scene = parse_scene(R"({"lights": [{"name": "Sun", "type": "directional", "direction": [0, 1, 0]}],
        "objects": [{"name": "Planet", "type": "sphere"}]})", "scene.json");
    RenderRequest req;
    req.objects = {"Plante"};
    try {
        render(*scene, req);
        FAIL() << "no error";
    } catch (const comp::Error& e) {
        EXPECT_STREQ(e.what(), "scene.json: no object named 'Plante' (did you mean 'Planet'?)");
    }
    req.objects = {};
    req.lights = {"Sunn"};
    req.pass = Pass::Shadow;
    EXPECT_THROW(render(*scene, req), comp::Error);
}

TEST(RasterScene, DefaultsAndTheMaterialTable) {
    auto scene = parse_scene(R"({"objects": [{"type": "cube", "material": {"name": "gold", "shininess": 10}},
        {"type": "quad"}, {"type": "rect2d", "left": 0, "right": 1, "bottom": 0, "top": 1, "color": [1, 0, 0, 0.5]}]})", "s.json");
    EXPECT_EQ(scene->width, 256);
    EXPECT_EQ(scene->samples, 1);
    EXPECT_EQ(object_names(*scene), (std::vector<std::string>{"object0", "object1", "object2"}));
    const Object& gold = scene->objects[0];
    EXPECT_FLOAT_EQ(gold.material.diffuse.x, 0.75164f);  // from the table
    EXPECT_FLOAT_EQ(gold.material.shininess, 10.f);     // overridden
    EXPECT_TRUE(gold.closed);
    EXPECT_FALSE(gold.transparent);
    EXPECT_TRUE(gold.depth_write);
    // The table's shininess column is already the exponent (0.6 * 128 = 76.8).
    EXPECT_FLOAT_EQ(find_material("ruby")->shininess, 76.8f);
    EXPECT_FLOAT_EQ(scene->objects[1].material.diffuse.x, 0.8f);  // OpenGL's default material
    const Object& rect = scene->objects[2];
    EXPECT_FALSE(rect.lit);
    EXPECT_TRUE(rect.transparent);
    EXPECT_FALSE(rect.depth_write);
}

TEST(RasterScene, TexturesAndMeshesResolveAgainstTheSceneFile) {
    const comp::test::TempDir dir("comp_raster_scene_test");
    comp::test::write_text(dir.path() / "tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    comp::test::write_text(dir.path() / "s.json", R"({"objects": [{"name": "T", "type": "mesh", "file": "tri.obj"}]})");
    auto scene = load_scene(dir.file("s.json"));
    ASSERT_EQ(scene->objects.size(), 1u);
    EXPECT_EQ(scene->objects[0].mesh->triangles.size(), 1u);
    EXPECT_FLOAT_EQ(scene->objects[0].mesh->normals[0].z, 1.f);  // no normals in the file: the face's
    std::string missing = R"({"objects": [{"type": "mesh", "file": "nope.obj"}]})";
    EXPECT_THROW(parse_scene(missing, dir.file("m.json")), comp::Error);
}
