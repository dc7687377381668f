// Hostile input (issue 16): every bad file, scene, mesh and texture gives a clear error that
// names the culprit — no crash, no hang, no unbounded memory. The hostile files are made
// here at run time and kept small (a "decompression bomb" is a header that claims a huge
// image). Library-level cases call comp directly; CLI cases run the `comp` binary
// (COMP_EXE) and check its exit status, its message, that nothing was written and that an
// existing output is intact. Every run that could hang on a FIFO is bounded in time.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "comp/deep.h"
#include "comp/error.h"
#include "comp/files.h"
#include "comp/image.h"
#include "comp/io.h"
#include "comp/limits.h"
#include "comp/raster/render.h"
#include "comp/stream.h"
// A unit test of private pieces too: the OBJ reader (parse_obj) is not public.
#include "raster/scene.h"
#include "support/files.h"

namespace fs = std::filesystem;
using namespace comp::raster;
using comp::test::quote;
using comp::test::slurp;

namespace {

// The message of what `f` throws as comp::Error, or "(no error)".
template <class F>
std::string error_of(F&& f) {
    try {
        f();
    } catch (const comp::Error& e) {
        return e.what();
    }
    return "(no error)";
}

std::string scene_error(const std::string& json) {
    return error_of([&] { parse_scene(json, "scene.json"); });
}

std::string obj_error(const std::string& text) {
    return error_of([&] { parse_obj(text, "m.obj"); });
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// A scene of a 256 x 256 frame with these objects (JSON text) and lights.
std::string scene_with(const std::string& objects, const std::string& lights = "[]", int side = 256) {
    return R"({"image": {"width": )" + std::to_string(side) + R"(, "height": )" + std::to_string(side) +
           R"(}, "camera": {"lookat": {"eye": [0, 0, 5], "at": [0, 0, 0]}}, "lights": )" + lights +
           R"(, "objects": )" + objects + "}";
}

// Big-endian 32 bits, and the CRC-32 PNG chunks carry.
void put32(std::string& s, std::uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) s += char((v >> shift) & 0xff);
}
std::uint32_t crc32(const std::string& bytes) {
    std::uint32_t c = 0xffffffffu;
    for (unsigned char b : bytes) {
        c ^= b;
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return ~c;
}
void png_chunk(std::string& png, const std::string& type, const std::string& data) {
    put32(png, std::uint32_t(data.size()));
    png += type + data;
    put32(png, crc32(type + data));
}
// A PNG of about 60 bytes whose header claims width x height RGBA pixels.
std::string png_bomb(std::uint32_t width, std::uint32_t height) {
    std::string png = "\x89PNG\r\n\x1a\n", ihdr;
    put32(ihdr, width);
    put32(ihdr, height);
    ihdr += std::string("\x08\x06\x00\x00\x00", 5);  // 8 bits, RGBA, deflate, no filter, no interlace
    png_chunk(png, "IHDR", ihdr);
    png_chunk(png, "IDAT", std::string("\x78\x9c\x03\x00\x00\x00\x00\x01", 8));
    png_chunk(png, "IEND", "");
    return png;
}

// A folder of the test's own, removed when the test passes.
class Hostile : public ::testing::Test {
  protected:
    void SetUp() override {
        std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
        dir_ = fs::temp_directory_path() / ("comp_hostile_" + std::to_string(::getpid()) + "_" + name);
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override {
        comp::set_memory_budget(0);
        if (!HasFailure()) fs::remove_all(dir_);
    }
    std::string path(const std::string& name) const { return (dir_ / name).string(); }
    std::string fifo(const std::string& name) const {
        std::string p = path(name);
        EXPECT_EQ(::mkfifo(p.c_str(), 0600), 0);
        return p;
    }

    fs::path dir_;
};

// ---- Size arithmetic and the memory budget ---------------------------------------------

TEST(HostileLimits, CheckedArithmeticNamesWhatOverflowed) {
    EXPECT_EQ(comp::checked_mul<std::size_t>(3, 4, "x"), 12u);
    EXPECT_EQ(comp::checked_add<std::int64_t>(-3, 4, "x"), 1);
    EXPECT_EQ(error_of([] { comp::checked_mul<std::size_t>(SIZE_MAX / 2, 3, "a frame"); }),
              "a frame: " + std::to_string(SIZE_MAX / 2) + " x 3 overflows");
    EXPECT_THROW(comp::checked_add<std::int64_t>(INT64_MAX, 1, "z"), comp::LimitError);
}

TEST(HostileLimits, MemorySizesParseLikeTheirUnits) {
    EXPECT_EQ(comp::parse_memory_size("4G"), std::size_t(4) << 30);
    EXPECT_EQ(comp::parse_memory_size("512M"), std::size_t(512) << 20);
    EXPECT_EQ(comp::parse_memory_size("512mb"), std::size_t(512) << 20);
    EXPECT_EQ(comp::parse_memory_size("1GiB"), std::size_t(1) << 30);
    EXPECT_EQ(comp::parse_memory_size("64K"), std::size_t(64) << 10);
    EXPECT_EQ(comp::parse_memory_size("1000"), 1000u);
    for (const char* bad : {"", "0", "G", "4X", "-1G", "4 G", "1.5G", "99999999999999T"})
        EXPECT_THROW(comp::parse_memory_size(bad), comp::Error) << bad;
    EXPECT_EQ(error_of([] { comp::parse_memory_size("lots"); }), "'lots' is not a memory size (e.g. 4G, 512M)");
}

TEST(HostileLimits, TheBudgetRefusesWithOneMessage) {
    EXPECT_GT(comp::memory_budget(), std::size_t(1) << 20);  // some fraction of a real machine
    comp::set_memory_budget(std::size_t(8) << 20);
    EXPECT_EQ(comp::memory_budget(), std::size_t(8) << 20);
    comp::reserve_memory(std::size_t(8) << 20, "fits");
    EXPECT_EQ(error_of([] { comp::reserve_memory((std::size_t(8) << 20) + 1, "a shadow map"); }),
              "a shadow map: needs 9 MiB, more than the memory budget of 8 MiB (raise it with --memory or COMP_MEMORY)");
    comp::set_memory_budget(0);
    EXPECT_GT(comp::memory_budget(), std::size_t(8) << 20);
}

// ---- Image allocation ------------------------------------------------------------------

TEST(HostileImage, TwoFarApartPixelsGiveAClearErrorNotAWrappedSize) {
    // The union of 1-pixel layers at (-2^29, -2^29) and (2^29-1, 2^29-1): 2^60 pixels of 16
    // bytes, which wrapped to 0 bytes before.
    comp::Box far{-(1 << 29), -(1 << 29), 1 << 29, 1 << 29};
    std::string e = error_of([&] { comp::Image im(comp::Box{0, 0, 1, 1}, far); });
    EXPECT_TRUE(has(e, "1073741824 x 1073741824 pixels")) << e;
    EXPECT_TRUE(has(e, "overflows")) << e;
    EXPECT_THROW(comp::Image(comp::Box{0, 0, 1, 1}, far, comp::Init::Uninitialized, true), comp::LimitError);
}

TEST(HostileImage, SidesPastAnIntAndSizesPastTheBudgetAreRefused) {
    comp::Box wide{INT_MIN, 0, INT_MAX, 1};
    EXPECT_EQ(wide.width(), INT_MAX);  // saturates instead of overflowing
    EXPECT_TRUE(has(error_of([&] { comp::Image im(wide, wide); }), "more than 2147483647 pixels"));
    comp::set_memory_budget(std::size_t(1) << 20);
    std::string e = error_of([] { comp::Image im(1024, 1024); });
    EXPECT_TRUE(has(e, "1024 x 1024 pixels")) << e;
    EXPECT_TRUE(has(e, "needs 16 MiB, more than the memory budget of 1 MiB")) << e;
    comp::Image small(128, 128);  // 256 KiB
    EXPECT_THROW(small.reset_data_window({0, 0, 1024, 1024}), comp::LimitError);
}

// ---- Reading files ---------------------------------------------------------------------

TEST_F(Hostile, OnlyRegularFilesAreReadAndNeverBlock) {
    comp::test::write_text(path("s.json"), "{}");
    EXPECT_EQ(comp::read_file(path("s.json"), 100, "scene file"), "{}");
    std::string f = fifo("pipe");
    auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(error_of([&] { comp::read_file(f, 100, "scene file"); }), f + ": is a FIFO, not a regular file");
    EXPECT_EQ(error_of([&] { comp::require_regular_file(f, "texture"); }), f + ": is a FIFO, not a regular file");
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
    EXPECT_EQ(error_of([&] { comp::read_file(dir_.string(), 100, "scene file"); }),
              dir_.string() + ": is a folder, not a regular file");
    EXPECT_EQ(error_of([] { comp::read_file("/dev/zero", 100, "OBJ mesh"); }),
              "/dev/zero: is a character device, not a regular file");
    EXPECT_EQ(error_of([&] { comp::read_file(path("nope"), 100, "scene file"); }),
              path("nope") + ": cannot open the scene file: No such file or directory");
    EXPECT_EQ(error_of([&] { comp::read_file(path("s.json"), 1, "scene file"); }),
              path("s.json") + ": the scene file is 2 bytes, more than the limit of 1 bytes");
}

TEST_F(Hostile, FifosAsSceneMeshAndTextureFailAtOnce) {
    std::string pipe = fifo("pipe");
    auto start = std::chrono::steady_clock::now();
    EXPECT_TRUE(has(error_of([&] { load_scene(pipe); }), "is a FIFO"));
    EXPECT_TRUE(has(error_of([&] { load_obj(pipe); }), "is a FIFO"));
    std::string e = error_of([&] {
        parse_scene(R"({"objects": [{"type": "quad", "texture": {"file": "pipe"}}]})", path("s.json"));
    });
    EXPECT_EQ(e, pipe + ": is a FIFO, not a regular file");
    e = error_of([&] { parse_scene(R"({"objects": [{"type": "mesh", "file": "pipe"}]})", path("s.json")); });
    EXPECT_EQ(e, pipe + ": is a FIFO, not a regular file");
    // An OBJ's mtllib is never opened (comp uses no OBJ materials): no hang on a FIFO there.
    comp::test::write_text(path("m.obj"), "mtllib pipe\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    EXPECT_EQ(load_obj(path("m.obj")).triangles.size(), 1u);
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

// ---- Scene JSON ------------------------------------------------------------------------

TEST(HostileScene, DeepNestingIsRefusedWhileParsing) {
    std::string deep = std::string(1000000, '[') + std::string(1000000, ']');
    EXPECT_EQ(scene_error(deep), "scene.json: [0][0][0][0][0][0][0][0]...: invalid JSON: nested more than 64 levels deep");
    std::string samples = R"({"samples": )" + std::string(100000, '[') + std::string(100000, ']') + R"(, "objects": []})";
    EXPECT_TRUE(has(scene_error(samples), "scene.json: samples[0][0]")) << scene_error(samples);
    // Within the nesting limit, a deep value where a number belongs is the usual field error.
    std::string nested = std::string(40, '[') + std::string(40, ']');
    EXPECT_EQ(scene_error(R"({"samples": )" + nested + R"(, "objects": []})"),
              "scene.json: samples: expected an integer, got an array " + std::string(37, '[') + "...");
    EXPECT_TRUE(has(scene_error(R"({"image": {"width": )" + nested + R"(}, "objects": []})"), "image.width: expected an integer"));
    EXPECT_TRUE(has(scene_error(R"({"objects": [{"type": "quad", "lit": false, "color": )" + nested + "}]}"),
                    "objects[0].color: expected an array of 3 to 4 numbers"));
}

TEST(HostileScene, JsonErrorsNameTheFileAndThePath) {
    EXPECT_EQ(scene_error(R"({"objects": [{"type": "sphere", "radius": 1e999}]})"),
              "scene.json: objects[0].radius: invalid JSON: number overflow parsing '1e999'");
    std::string e = scene_error(R"({"objects": [{"type": "quad"}, {"type": ]})");
    EXPECT_EQ(e.rfind("scene.json: (top level): invalid JSON: parse error at line 1, column 41", 0), 0u) << e;
    EXPECT_TRUE(has(e, "(while reading objects[1].type)")) << e;
}

TEST(HostileScene, NumbersBeyondFloatAndIntegersBeyondLongAreRangeErrors) {
    EXPECT_EQ(scene_error(R"({"objects": [{"type": "sphere", "radius": 1e308}]})"),
              "scene.json: objects[0].radius: 1e+308 is out of range [1e-09, 3.40282e+38]");
    EXPECT_TRUE(has(scene_error(R"({"lights": [{"type": "spot", "position": [1e308, 0, 0], "direction": [0, 0, -1]}], "objects": []})"),
                    "lights[0].position[0]: 1e+308 is out of range"));
    EXPECT_EQ(scene_error(R"({"samples": 18446744073709551615, "objects": []})"),
              "scene.json: samples: 18446744073709551615 is out of range [1, 256]");
    EXPECT_EQ(scene_error(R"({"samples": 257, "objects": []})"), "scene.json: samples: 257 is out of range [1, 256]");
    EXPECT_EQ(max_samples, 256);
}

TEST(HostileScene, ShapeCountsAreHeldToTheirLimits) {
    EXPECT_EQ(scene_error(R"({"objects": [{"type": "sphere", "slices": 4096, "stacks": 4096}]})"),
              "scene.json: objects[0].stacks: 4096 slices x 4096 stacks is more than 262144 facets (more than any frame shows)");
    EXPECT_TRUE(has(scene_error(R"({"objects": [{"type": "cylinder", "slices": 1024, "stacks": 512}]})"), "more than 262144 facets"));
    EXPECT_EQ(scene_error(R"({"objects": [{"type": "cylinder", "slices": 512, "stacks": 512}]})"), "(no error)");
    EXPECT_EQ(scene_error(R"({"objects": [{"type": "stars", "count": 1000000}]})"),
              "scene.json: objects[0].count: 1000000 is out of range [1, 100000]");
    EXPECT_EQ(scene_error(R"({"objects": [{"type": "quad", "texture": {"checker": {"size": 8192}}}]})"),
              "scene.json: objects[0].texture.checker.size: 8192 is out of range [1, 4096]");
    std::string many = "[";
    for (int i = 0; i <= 10000; ++i) many += std::string(i ? "," : "") + R"({"type": "quad"})";
    EXPECT_EQ(scene_error(R"({"objects": )" + many + "]}"), "scene.json: objects: 10001 objects; at most 10000");
}

TEST(HostileScene, DuplicateNamesAreFoundInLinearTime) {
    std::string objects = "[";
    for (int i = 0; i < 9999; ++i) objects += std::string(i ? "," : "") + R"({"type": "quad"})";
    auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(parse_scene(R"({"objects": )" + objects + "]}", "s.json")->objects.size(), 9999u);
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));  // the quadratic check took minutes
    EXPECT_EQ(scene_error(R"({"objects": )" + objects + R"(, {"type": "cube", "name": "object17"}]})"),
              "scene.json: objects[9999].name: duplicate object name 'object17'");
}

// ---- OBJ meshes ------------------------------------------------------------------------

const std::string three_vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

TEST(HostileObj, FaceIndicesOutOfRangeNameTheLineAndTheCorner) {
    EXPECT_EQ(obj_error(three_vertices + "f 1 2 2147483647\n"),
              "m.obj: line 4: face corner 3: position index 2147483647 is out of range (3 positions so far)");
    EXPECT_EQ(obj_error(three_vertices + "f 1 2 4\n"),
              "m.obj: line 4: face corner 3: position index 4 is out of range (3 positions so far)");
    EXPECT_EQ(obj_error(three_vertices + "f -4 1 2\n"),
              "m.obj: line 4: face corner 1: position index -4 is out of range (3 positions so far)");
    EXPECT_EQ(obj_error(three_vertices + "f 1 2 99999999999999999999\n"),
              "m.obj: line 4: face corner 3: position index 1000000000000000000 is out of range (3 positions so far)");
    EXPECT_EQ(obj_error(three_vertices + "f 0 1 2\n"), "m.obj: line 4: face corner 1: position index 0 or missing (OBJ counts from 1)");
    EXPECT_EQ(obj_error("f 1 2 3\n" + three_vertices), "m.obj: line 1: face corner 1: position index 1 is out of range (0 positions so far)");
}

TEST(HostileObj, NormalAndTextureIndicesAreCheckedToo) {
    std::string vn = three_vertices + "vn 0 0 1\n";
    EXPECT_EQ(obj_error(vn + "f 1//1 2//1 3//2\n"), "m.obj: line 5: face corner 3: normal index 2 is out of range (1 normal so far)");
    // -2 with one normal resolves to -1, which tinyobjloader reads as "no normal".
    EXPECT_EQ(obj_error(vn + "f 1//-2 2//1 3//1\n"), "m.obj: line 5: face corner 1: normal index -2 is out of range (1 normal so far)");
    std::string vt = three_vertices + "vt 0 0\nvt 1 0\n";
    EXPECT_EQ(obj_error(vt + "f 1/1 2/2 3/3\n"),
              "m.obj: line 6: face corner 3: texture coordinate index 3 is out of range (2 texture coordinates so far)");
    EXPECT_EQ(obj_error(vt + "f 1/1/1 2/2 3/-3\n"),
              "m.obj: line 6: face corner 1: normal index 1 is out of range (0 normals so far)");
    EXPECT_TRUE(has(obj_error(vt + "f 1/1 2/2 3/-3\n"), "texture coordinate index -3 is out of range"));
}

TEST(HostileObj, ValidRelativeIndicesAndPolygonsStillLoad) {
    Mesh m = parse_obj(three_vertices + "v 1 1 0\nvn 0 0 1\nvt 0 0\nf -4/-1/-1 -3/1/1 -2/1/1 -1/1/1\n", "m.obj");
    EXPECT_EQ(m.triangles.size(), 2u);
    EXPECT_FLOAT_EQ(m.normals[0].z, 1.f);
    // Tag lines (tinyobjloader builds arrays of up to 8192 entries for each) are ignored.
    EXPECT_EQ(parse_obj("t crease 8192/8192/8192\n" + three_vertices + "f 1 2 3\n", "m.obj").triangles.size(), 1u);
}

TEST(HostileObj, NonFiniteAndOverflowingNumbersAreRefused) {
    EXPECT_EQ(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 1e999\nf 1 2 3\n"), "m.obj: vertex position 3 is not a finite number");
    EXPECT_EQ(obj_error("v 0 0 0\nv 1 0 0\nv 0 1 1e2147483648\nf 1 2 3\n"), "m.obj: line 3: the number '1e2147483648' is out of range");
    EXPECT_EQ(obj_error(three_vertices + "vn 0 0 1e999\nf 1//1 2//1 3//1\n"), "m.obj: vertex normal 1 is not a finite number");
}

TEST(HostileObj, TriangleCountsAreCheckedBeforeParsing) {
    EXPECT_EQ(obj_error(three_vertices), "m.obj: OBJ file has no triangles");
    comp::set_memory_budget(1024);
    std::string e = obj_error(three_vertices + "f 1 2 3\nf 1 2 3\nf 1 2 3\nf 1 2 3\nf 1 2 3\nf 1 2 3\n");
    EXPECT_TRUE(has(e, "m.obj: an OBJ mesh of 6 triangles: needs 1 MiB, more than the memory budget of 0 MiB")) << e;
    comp::set_memory_budget(0);
}

// ---- Textures --------------------------------------------------------------------------

TEST_F(Hostile, ADecompressionBombTextureIsRefusedBeforeDecoding) {
    comp::test::write_text(path("bomb.png"), png_bomb(60000, 60000));  // 60 bytes that claim 57 GB of float pixels
    comp::set_memory_budget(std::size_t(256) << 20);
    std::string e = error_of([&] {
        parse_scene(R"({"objects": [{"type": "quad", "texture": {"file": "bomb.png"}}]})", path("s.json"));
    });
    EXPECT_EQ(e.rfind(path("bomb.png") + ": an image of 60000 x 60000 pixels", 0), 0u) << e;
    EXPECT_TRUE(has(e, "more than the memory budget of 256 MiB")) << e;
}

TEST_F(Hostile, ATextureWhoseFrameIsHugeIsRefusedByItsSide) {
    // 1 pixel of data in a display window of 100000^2: the texture would be the whole window.
    comp::Image im(comp::Box{0, 0, 100000, 100000}, comp::Box{0, 0, 1, 1});
    comp::write(im, path("wide.exr"));
    std::string e = error_of([&] {
        parse_scene(R"({"objects": [{"type": "quad", "texture": {"file": "wide.exr"}}]})", path("s.json"));
    });
    EXPECT_EQ(e, path("wide.exr") + ": a texture of 100000 x 100000 texels; at most 16384 on a side");
}

// ---- PNG and JPEG through comp's own readers (libcomp/src/codec8.h) ------------------------

// A valid 64 x 48 RGBA PNG and a JPEG, written by comp.
std::string small_file(const std::string& p) {
    comp::Image im(64, 48);
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) im.set(x, y, {x / 64.f, y / 48.f, 0.5f, 1.f});
    comp::write(im, p);
    return slurp(p);
}

TEST_F(Hostile, TruncatedPngAndJpegAreErrorsNamingTheFile) {
    for (const char* name : {"t.png", "t.jpg"}) {
        const std::string whole = small_file(path(name));
        for (std::size_t keep : {std::size_t(8), std::size_t(40), whole.size() / 2, whole.size() - 12}) {
            comp::test::write_text(path(name), whole.substr(0, keep));
            const std::string e = error_of([&] { comp::read(path(name)); });
            EXPECT_EQ(e.rfind(path(name) + ": ", 0), 0u) << keep << ": " << e;
            // Streamed as the command reads it: the same, on the band that runs out.
            const std::string b = error_of([&] {
                auto src = comp::open_band_source(path(name));
                comp::Image band(src->display(), src->data());
                src->read(band);
            });
            EXPECT_EQ(b.rfind(path(name) + ": ", 0), 0u) << keep << ": " << b;
        }
    }
}

TEST_F(Hostile, APngWithABadCrcIsRefused) {
    const std::string good = small_file(path("c.png"));
    // The CRC of the header (bytes 29-32) and of the first image data chunk.
    const std::size_t idat = good.find("IDAT") - 4;
    std::uint32_t idat_length = 0;
    for (int i = 0; i < 4; ++i) idat_length = idat_length << 8 | std::uint8_t(good[idat + i]);
    for (std::size_t crc : {std::size_t(29), idat + 8 + idat_length}) {
        std::string png = good;
        png[crc] = char(png[crc] ^ 0x01);
        comp::test::write_text(path("c.png"), png);
        const std::string e = error_of([&] { comp::read(path("c.png")); });
        EXPECT_EQ(e.rfind(path("c.png") + ": PNG: ", 0), 0u) << e;
        EXPECT_TRUE(has(e, "checksum") || has(e, "crc") || has(e, "CRC")) << e;
    }
}

TEST_F(Hostile, HugeDeclaredPngAndJpegSizesAreHeldToTheBudget) {
    comp::set_memory_budget(std::size_t(256) << 20);
    comp::test::write_text(path("bomb.png"), png_bomb(60000, 60000));
    std::string e = error_of([&] { comp::read(path("bomb.png")); });
    EXPECT_EQ(e.rfind(path("bomb.png") + ": an image of 60000 x 60000 pixels", 0), 0u) << e;
    // Streamed, only rows are held; a row of 2^24 pixels (400 MB as floats) is past it too.
    comp::test::write_text(path("wide.png"), png_bomb(1u << 24, 1));
    e = error_of([&] { comp::open_band_source(path("wide.png")); });
    EXPECT_EQ(e.rfind(path("wide.png") + ": ", 0), 0u) << e;
    EXPECT_TRUE(has(e, "more than the memory budget of 256 MiB")) << e;
    // A JPEG whose frame header claims 65000 x 65000 pixels (4 GB decoded).
    std::string jpeg = small_file(path("big.jpg"));
    const std::size_t sof = jpeg.find("\xff\xc0");
    ASSERT_NE(sof, std::string::npos);
    jpeg[sof + 5] = jpeg[sof + 7] = char(0xfd);  // height and width high bytes: 0xfdxx
    jpeg[sof + 6] = jpeg[sof + 8] = char(0xe8);
    comp::test::write_text(path("big.jpg"), jpeg);
    e = error_of([&] { comp::open_band_source(path("big.jpg")); });
    EXPECT_EQ(e.rfind(path("big.jpg") + ": ", 0), 0u) << e;
    EXPECT_TRUE(has(e, "more than the memory budget of 256 MiB")) << e;
}

// ---- Rendering -------------------------------------------------------------------------

TEST(HostileRender, TheFrameAndItsShadowMapsAreHeldToTheBudget) {
    auto big = parse_scene(scene_with(R"([{"type": "cube", "transform": [{"scale": 8}]}])", "[]", 2048), "big.json");
    comp::set_memory_budget(std::size_t(32) << 20);
    EXPECT_TRUE(has(error_of([&] { render(*big, {}); }), "big.json: a render of 2048 x 2048 pixels: needs 64 MiB"));
    // A point light inside the scene gets a cube map: six faces of 1024^2 floats, 24 MiB.
    auto cube = parse_scene(scene_with(R"([{"type": "cube", "transform": [{"scale": 8}]}])",
                                       R"([{"position": [0, 0, 0], "shadow": {"size": 1024}}])", 64),
                            "cube.json");
    comp::set_memory_budget(std::size_t(20) << 20);
    std::string e = error_of([&] { render(*cube, {}); });
    EXPECT_TRUE(has(e, "cube.json: a render of 64 x 64 pixels and its shadow maps: needs 25 MiB")) << e;
    comp::set_memory_budget(0);
    EXPECT_EQ(render(*cube, {}).data(), (comp::Box{0, 0, 64, 64}));
}

// Order-independent transparency keeps every transparent fragment of a tile until the tile
// is composited: 400 overlapping quads over a 64-pixel tile are 1.6 million fragments, which
// the budget must refuse by name before the list grows past it.
TEST(HostileRender, TransparentOverdrawIsHeldToTheBudget) {
    std::string quads = "[";
    for (int i = 0; i < 400; ++i)
        quads += std::string(i ? "," : "") + R"({"type": "quad", "alpha": 0.01, "transform": [{"translate": [-2, -2, )" +
                 std::to_string(i * 0.001) + R"(]}, {"scale": 4}]})";
    std::string json = scene_with(quads + "]", "[]", 64);
    json.insert(1, R"("transparency": "order_independent", )");
    auto scene = parse_scene(json, "overdraw.json");
    comp::set_memory_budget(std::size_t(16) << 20);
    const std::string e = error_of([&] { render(*scene, {}); });
    EXPECT_TRUE(has(e, "overdraw.json: order-independent transparency keeping")) << e;
    EXPECT_TRUE(has(e, "more than the memory budget of 16 MiB")) << e;
    comp::set_memory_budget(std::size_t(1) << 30);
    const comp::Image drawn = render(*scene, {});
    EXPECT_GT(drawn.at(32, 32)[3], 0.9f);  // 1 - 0.99^400 = 0.982
    comp::set_memory_budget(0);
}

TEST(HostileRender, HugeCoordinatesRenderWithoutUndefinedBehaviour) {
    // Finite values that overflow to infinity inside the pipeline (run under UBSan: no
    // float-to-int conversion of NaN or infinity, no 64-bit overflow in edge setup).
    const char* huge_texture = R"([{"type": "quad", "lit": false, "transform": [{"scale": 4}],
        "texture": {"checker": {}, "transform": [{"scale": 3e38}], "min_filter": "nearest_mipmap_nearest"}}])";
    auto textured = parse_scene(scene_with(huge_texture), "t.json");
    render(*textured, {});
    const char* far_spot = R"([{"type": "spot", "position": [3e38, 3e38, 0], "direction": [-1, -1, 0],
        "shadow": {"size": 64}}])";
    auto spot = parse_scene(scene_with(R"([{"type": "sphere"}, {"type": "cube", "transform": [{"translate": [3e38, 0, 0]}]}])", far_spot), "s.json");
    for (Pass p : {Pass::Color, Pass::Shadow, Pass::Depth}) {
        RenderRequest request;
        request.pass = p;
        render(*spot, request);
    }
    // A rotated, hugely scaled sphere: NaN positions, which reached int(floor(NaN)) in the
    // shadow lookup.
    auto nan = parse_scene(scene_with(R"([{"type": "sphere"}, {"type": "sphere", "transform": [{"rotate": [45, 1, 1, 0]},
        {"scale": 3e38}, {"translate": [1, -1, 0]}]}])", R"([{"type": "spot", "position": [1, 1, 1], "direction": [-1, -1, -1],
        "shadow": {"size": 32}}])", 32), "n.json");
    render(*nan, {});
    Mesh m = parse_obj("v 0 0 0\nv 3e38 0 0\nv 0 -3e38 0\nf 1 2 3\n", "m.obj");
    EXPECT_EQ(m.triangles.size(), 1u);
}

TEST(HostileRender, AbsurdThreadCountsAreCappedByTheMachine) {
    auto s = parse_scene(scene_with(R"([{"type": "quad"}])", "[]", 32), "s.json");
    auto start = std::chrono::steady_clock::now();
    RenderRequest request;
    request.threads = 1000000;
    render(*s, request);
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
}

// ---- The comp command ------------------------------------------------------------------

struct CliResult {
    int status = -1;
    std::string err;
};

class HostileCli : public Hostile {
  protected:
    // Runs comp in the test's folder with `env` (e.g. "COMP_MEMORY=1M") before it, killed
    // after 30 s, so that a hang fails the test instead of hanging the suite.
    CliResult comp(const std::vector<std::string>& args, const std::string& env = "") {
        std::string cmd = "cd " + quote(dir_.string()) + " && " + env + " timeout 30 " + quote(COMP_EXE);
        for (const auto& a : args) cmd.append(" ").append(quote(a));
        cmd.append(" >/dev/null 2>").append(quote(path("stderr.txt")));
        int raw = std::system(cmd.c_str());
        CliResult r;
        r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
        r.err = slurp(path("stderr.txt"));
        return r;
    }
    // Fails with exit 1 and a message containing `culprit`, leaving keep.exr as it was.
    void expect_refused(const std::vector<std::string>& args, const std::string& culprit, const std::string& env = "") {
        comp::test::write_text(path("keep.exr"), "precious");
        std::vector<std::string> all = args;
        all.insert(all.end(), {"-o", "keep.exr"});
        CliResult r = comp(all, env);
        EXPECT_EQ(r.status, 1) << r.err;
        EXPECT_TRUE(has(r.err, culprit)) << r.err;
        EXPECT_EQ(slurp(path("keep.exr")), "precious");
        for (const auto& entry : fs::directory_iterator(dir_))
            EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
    }
};

TEST_F(HostileCli, TwoFarApartLayersWithSaveFailCleanly) {
    comp::Image a(comp::Box{0, 0, 1, 1}, comp::Box{-(1 << 29), -(1 << 29), -(1 << 29) + 1, -(1 << 29) + 1});
    comp::Image b(comp::Box{0, 0, 1, 1}, comp::Box{(1 << 29) - 1, (1 << 29) - 1, 1 << 29, 1 << 29});
    comp::write(a, path("a.exr"));
    comp::write(b, path("b.exr"));
    expect_refused({"-e", "X = A over B", "A=a.exr", "B=b.exr", "--save", "X=x.exr"}, "1073741824 x 1073741824 pixels");
    EXPECT_FALSE(fs::exists(path("x.exr")));
}

TEST_F(HostileCli, FifoSceneMeshAndTextureFailFast) {
    fifo("pipe");
    comp::test::write_text(path("mesh.json"), R"({"objects": [{"type": "mesh", "file": "pipe"}]})");
    comp::test::write_text(path("tex.json"), R"({"objects": [{"type": "quad", "texture": {"file": "pipe"}}]})");
    expect_refused({"-e", "render(\"pipe\")"}, "pipe: is a FIFO, not a regular file");
    expect_refused({"-e", "render(\"mesh.json\")"}, "pipe: is a FIFO, not a regular file");
    expect_refused({"-e", "render(\"tex.json\")"}, "pipe: is a FIFO, not a regular file");
}

TEST_F(HostileCli, BadScenesAndMeshesNameTheCulprit) {
    comp::test::write_text(path("deep.json"), std::string(1000000, '[') + std::string(1000000, ']'));
    expect_refused({"-e", "render(\"deep.json\")"}, "deep.json: [0][0][0][0][0][0][0][0]...: invalid JSON: nested more than 64 levels deep");
    comp::test::write_text(path("num.json"), R"({"objects": [{"type": "sphere", "radius": 1e999}]})");
    expect_refused({"-e", "render(\"num.json\")"}, "num.json: objects[0].radius: invalid JSON: number overflow parsing '1e999'");
    comp::test::write_text(path("m.obj"), three_vertices + "f 1 2 2147483647\n");
    comp::test::write_text(path("m.json"), R"({"objects": [{"type": "mesh", "file": "m.obj"}]})");
    expect_refused({"-e", "render(\"m.json\")"}, "m.obj: line 4: face corner 3: position index 2147483647 is out of range");
    comp::test::write_text(path("big.json"), R"({"objects": [{"type": "sphere", "slices": 4096, "stacks": 4096}]})");
    expect_refused({"-e", "render(\"big.json\")"}, "big.json: objects[0].stacks: 4096 slices x 4096 stacks");
}

TEST_F(HostileCli, TheMemoryBudgetAndTheTriangleLimitComeFromTheEnvironment) {
    comp::test::write_text(path("s.json"), scene_with(R"([{"type": "cube", "transform": [{"scale": 8}]}])", "[]", 1024));
    // Drawn whole (a saved value), the render is refused; streamed into the output, its bands.
    expect_refused({"-e", "X = render(\"s.json\")\nX", "--save", "X=x.exr"},
                   "s.json: a render of 1024 x 1024 pixels: needs 16 MiB, more than the memory budget of 1 MiB", "COMP_MEMORY=1M");
    expect_refused({"-e", "render(\"s.json\")"},
                   "bands of 64 rows for a result 1024 pixels wide: needs 2 MiB, more than the memory budget of 1 MiB",
                   "COMP_MEMORY=1M");
    expect_refused({"-e", "render(\"s.json\")"}, "COMP_MEMORY: 'plenty' is not a memory size", "COMP_MEMORY=plenty");
    comp::test::write_text(path("t.json"), R"({"objects": [{"type": "sphere"}]})");
    expect_refused({"-e", "render(\"t.json\")"}, "t.json: objects[0]: the scene has more than 100 triangles (raise the limit with COMP_MAX_TRIANGLES)",
                   "COMP_MAX_TRIANGLES=100");
    expect_refused({"-e", "render(\"t.json\")"}, "COMP_MAX_TRIANGLES: '0' is not a positive whole number", "COMP_MAX_TRIANGLES=0");
    expect_refused({"-e", "render(\"t.json\")"}, "COMP_MAX_TRIANGLES: 'many' is not a positive whole number",
                   "COMP_MAX_TRIANGLES=many");
    comp::test::write_text(path("keep.exr"), "precious");
    EXPECT_EQ(comp({"-e", "render(\"t.json\")", "-o", "ok.exr"}, "COMP_MEMORY=64M COMP_MAX_TRIANGLES=1000").status, 0);
    EXPECT_TRUE(fs::exists(path("ok.exr")));
}

TEST_F(HostileCli, RenderSamplesBeyondTheOneLimitFail) {
    comp::test::write_text(path("s.json"), R"({"objects": [{"type": "quad"}]})");
    comp::test::write_text(path("keep.exr"), "precious");
    CliResult r = comp({"-e", "render(\"s.json\", samples=1000)", "-o", "keep.exr"});
    EXPECT_NE(r.status, 0);
    EXPECT_TRUE(has(r.err, "256")) << r.err;  // the one limit, comp::raster::max_samples
    EXPECT_EQ(slurp(path("keep.exr")), "precious");
}

// ---- The command line's own limits -----------------------------------------------------

// Options whose values are out of bounds are usage errors (exit 2), found before any input is
// read or anything written; the message names the option and the value.
class HostileCommandLine : public HostileCli {
  protected:
    // Runs comp with `args` and `-o keep.exr`; expects `status`, a message containing
    // `culprit`, keep.exr as it was, no temporary left and an answer within 10 s.
    void expect_status(int status, const std::vector<std::string>& args, const std::string& culprit,
                       const std::string& env = "") {
        comp::test::write_text(path("keep.exr"), "precious");
        std::vector<std::string> all = args;
        all.insert(all.end(), {"-o", "keep.exr"});
        const auto start = std::chrono::steady_clock::now();
        CliResult r = comp(all, env);
        EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10)) << r.err;
        EXPECT_EQ(r.status, status) << r.err;
        EXPECT_TRUE(has(r.err, culprit)) << r.err;
        EXPECT_TRUE(slurp(path("keep.exr")) == "precious") << "keep.exr was overwritten";
        for (const auto& entry : fs::directory_iterator(dir_))
            EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
    }
    // A scene whose render fills its frame of side x side pixels.
    void write_scene(int side) {
        comp::test::write_text(path("s.json"), scene_with(R"([{"type": "cube", "transform": [{"scale": 8}]}])", "[]", side));
    }
};

TEST_F(HostileCommandLine, MemoryOptionSetsTheBudgetAndRefusesWhatIsNotASize) {
    write_scene(1024);
    const std::vector<std::string> render = {"-e", "render(\"s.json\")"};
    auto with = [&](std::vector<std::string> first) {
        first.insert(first.end(), render.begin(), render.end());
        return first;
    };
    expect_status(2, with({"--memory", "4X"}), "comp: --memory: '4X' is not a memory size (e.g. 4G, 512M)");
    expect_status(2, with({"--memory", "0"}), "comp: --memory: '0' is not a memory size");
    expect_status(2, with({"--memory", ""}), "comp: --memory: '' is not a memory size");
    expect_status(2, with({"--memory", "99999999999T"}), "comp: --memory: '99999999999T' is not a memory size");
    expect_status(1, with({"--memory", "1M"}), "bands of 64 rows for a result 1024 pixels wide: needs 2 MiB, more than the memory budget of 1 MiB");
    // --memory replaces COMP_MEMORY, even one that is not a size.
    expect_status(1, with({"--memory", "1M"}), "more than the memory budget of 1 MiB", "COMP_MEMORY=64G");
    EXPECT_EQ(comp(with({"--memory", "64M", "-o", "ok.exr"}), "COMP_MEMORY=plenty").status, 0);
    EXPECT_TRUE(fs::exists(path("ok.exr")));
}

TEST_F(HostileCommandLine, ThreadsBeyondTheLimitOrNegativeAreUsageErrors) {
    write_scene(32);
    const std::string script = "render(\"s.json\")";
    expect_status(2, {"--threads", "70000", "-e", script}, "--threads: 70000 is out of range: expected 0 to 1024 threads");
    expect_status(2, {"--threads", "1025", "-e", script}, "--threads: 1025 is out of range: expected 0 to 1024 threads");
    expect_status(2, {"--threads", "99999999999", "-e", script}, "--threads: 99999999999 is out of range");
    expect_status(2, {"--threads", "-1", "-e", script}, "--threads: -1 is out of range: expected 0 to 1024 threads");
    expect_status(2, {"--threads", "many", "-e", script}, "--threads: 'many' is not a number");
    EXPECT_EQ(comp({"--threads", "1024", "-e", script, "-o", "ok.exr"}).status, 0);
    EXPECT_TRUE(fs::exists(path("ok.exr")));
}

TEST_F(HostileCommandLine, FrameRangesBeyondTheLimitsAreUsageErrorsAtOnce) {
    write_scene(32);
    const std::string script = "render(\"s.json\")";
    expect_status(2, {"--frames", "0-2147483647", "-e", script},
                  "--frames 0-2147483647: frame 2147483647 is past the last frame number, 999999999");
    expect_status(2, {"--frames", "0-99999999999999999999", "-e", script}, "frame 99999999999999999999 is past the last");
    expect_status(2, {"--frames", "1-1000000000", "-e", script}, "frame 1000000000 is past the last frame number");
    expect_status(2, {"--frames", "1-1000001", "-e", script},
                  "--frames 1-1000001: 1000001 frames, more than 1000000 in one run");
    expect_status(2, {"--frames", "0-999999999", "--check", "-e", script}, "1000000000 frames, more than 1000000");
    expect_status(2, {"--frames", "-5", "-e", script}, "--frames: expected A-B (e.g. 1-48, 1-48x2, 1,5,10-20), got '-5'");
    expect_status(2, {"--frames", "9-3", "-e", script}, "--frames: the range 9-3 runs backwards");
    // The last frame number itself is fine.
    EXPECT_EQ(comp({"--frames", "999999999", "-e", script, "-o", "ok.#########.exr"}).status, 0);
    EXPECT_TRUE(fs::exists(path("ok.999999999.exr")));
}

TEST_F(HostileCommandLine, TheScriptMustBeARegularFile) {
    fifo("pipe");
    fs::create_directories(path("folder"));
    expect_status(1, {"pipe"}, "comp: pipe: is a FIFO, not a regular file");
    expect_status(1, {"/dev/zero"}, "comp: /dev/zero: is a character device, not a regular file");
    expect_status(1, {"folder"}, "comp: folder: is a folder, not a regular file");
    expect_status(1, {"missing.comp"}, "comp: missing.comp: cannot open the script: No such file or directory");
    comp::test::write_text(path("huge.comp"), std::string((16 << 20) + 1, ' '));
    expect_status(1, {"huge.comp"}, "comp: huge.comp: the script is 16777217 bytes, more than the limit of 16777216 bytes");
}

TEST_F(HostileCommandLine, RenderSamplesPastTheRenderersLimitAreScriptErrors) {
    write_scene(32);
    // At check time, with and without --check: exit 2, E212 naming the one limit.
    expect_status(2, {"-e", "render(\"s.json\", samples=1000)"},
                  "samples= of render() must be a whole number from 1 to 256 (not per frame)");
    expect_status(2, {"--check", "-e", "render(\"s.json\", samples=257)"}, "from 1 to 256");
    EXPECT_EQ(comp({"-e", "render(\"s.json\", samples=256)", "-o", "ok.exr"}).status, 0);
}

}  // namespace

// ---- Image files, outputs and temporaries (comp::read, comp::write, comp/stream.h) ------

#include <signal.h>
#include <spawn.h>

#include "comp/stream.h"

extern char** environ;

namespace {

// A valid 1 x 1 EXR (no compression) with one header attribute's bytes replaced: the first
// `old_bytes` found are overwritten by `new_bytes` (the same length).
std::string patched_exr(const std::string& path, const std::string& old_bytes, const std::string& new_bytes) {
    comp::WriteOptions none;
    none.compression = "none";
    comp::write(comp::Image(1, 1), path, none);
    std::string bytes = slurp(path);
    const std::size_t at = bytes.find(old_bytes);
    EXPECT_NE(at, std::string::npos);
    if (at != std::string::npos) bytes.replace(at, new_bytes.size(), new_bytes);
    comp::test::write_text(path, bytes);
    return path;
}

std::string le32(std::int32_t v) {
    std::string s;
    for (int shift = 0; shift < 32; shift += 8) s += char((std::uint32_t(v) >> shift) & 0xff);
    return s;
}

// "dataWindow", its type and size, then the window's corners.
std::string data_window_attribute(std::int32_t x0, std::int32_t y0, std::int32_t x1, std::int32_t y1) {
    return std::string("dataWindow\0box2i\0", 17) + le32(16) + le32(x0) + le32(y0) + le32(x1) + le32(y1);
}

// Two 1-pixel EXRs at (-2^29, -2^29) and (2^29 - 1, 2^29 - 1): their union is 2^30 x 2^30.
void write_far_apart_pair(const std::string& a, const std::string& b) {
    comp::write(comp::Image(comp::Box{0, 0, 1, 1}, comp::Box{-(1 << 29), -(1 << 29), -(1 << 29) + 1, -(1 << 29) + 1}), a);
    comp::write(comp::Image(comp::Box{0, 0, 1, 1}, comp::Box{(1 << 29) - 1, (1 << 29) - 1, 1 << 29, 1 << 29}), b);
}

}  // namespace

TEST_F(Hostile, FifosAndDevicesAsImagesFailAtOnce) {
    std::string pipe = fifo("pipe.exr");
    auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(error_of([&] { comp::read(pipe); }), pipe + ": is a FIFO, not a regular file");
    EXPECT_EQ(error_of([&] { comp::open_band_source(pipe); }), pipe + ": is a FIFO, not a regular file");
    EXPECT_EQ(error_of([] { comp::read("/dev/zero"); }), "/dev/zero: is a character device, not a regular file");
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

TEST_F(Hostile, AnExrHeaderClaimingAHugeDataWindowIsRefusedBeforeAnyChunkList) {
    // 2^30 x 2^30, as in the issue (OpenEXRCore itself refuses corners past 2^30 - 2).
    const std::string big = patched_exr(path("big.exr"), data_window_attribute(0, 0, 0, 0),
                                        data_window_attribute(-(1 << 29), -(1 << 29), (1 << 29) - 1, (1 << 29) - 1));
    EXPECT_LT(fs::file_size(big), 1000u);
    auto start = std::chrono::steady_clock::now();
    for (const std::string& e : {error_of([&] { comp::read(big); }), error_of([&] { comp::open_band_source(big); })}) {
        EXPECT_TRUE(has(e, big + ": ")) << e;
        EXPECT_TRUE(has(e, "chunks, more than a file of")) << e;
    }
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
    // A window whose corner is INT_MAX cannot become a half-open box.
    const std::string edge = patched_exr(path("edge.exr"), data_window_attribute(0, 0, 0, 0),
                                         data_window_attribute(INT_MAX, 0, INT_MAX, 0));
    EXPECT_TRUE(has(error_of([&] { comp::read(edge); }), edge + ": ")) << error_of([&] { comp::read(edge); });
}

// Few chunks but wide ones: 300,000 x 9 pixels in a file of a few hundred bytes fits the
// chunk table and the budget, and would be allocated (and zero-filled) before the first
// chunk fails to decode; the header is refused against the file's size instead.
TEST_F(Hostile, AnExrDeclaringMorePixelsThanItsSizeCanHoldIsRefusedBeforeAllocating) {
    const std::string wide = patched_exr(path("wide.exr"), data_window_attribute(0, 0, 0, 0),
                                         data_window_attribute(0, 0, 299999, 8));
    for (const std::string& e : {error_of([&] { comp::read(wide); }), error_of([&] { comp::open_band_source(wide); })}) {
        EXPECT_TRUE(has(e, wide + ": the EXR header's data window [0,300000)x[0,9) declares")) << e;
        EXPECT_TRUE(has(e, "at its compression's best ratio")) << e;
    }
}

TEST_F(Hostile, AnExrAttributeClaimingMoreBytesThanTheFileIsNotAllocated) {
    // The compression attribute's size (1) becomes 1.66 GB in a file of a few hundred bytes.
    const std::string lie = patched_exr(path("lie.exr"), std::string("compression\0compression\0", 24) + le32(1),
                                        std::string("compression\0compression\0", 24) + le32(1660000000));
    for (const std::string& e : {error_of([&] { comp::read(lie); }), error_of([&] { comp::open_band_source(lie); })})
        EXPECT_TRUE(has(e, lie + ": EXR header attribute 'compression' (compression) claims 1660000000 bytes")) << e;
}

// OpenEXR's C++ reader takes a channel list and a fixed-size value by their contents, not
// by the size declared before them: a declared size that differs would make it read the
// following attributes from bytes the size check never walked (deep_fuzz found a channel
// list 3 bytes past its size, after which OpenEXR read a 1.86 GB string length). Refused.
TEST_F(Hostile, AnExrAttributeWhoseDeclaredSizeIsNotItsValuesIsRefused) {
    // comp writes A, B, G, R: four names and entries, and the empty name, 73 bytes.
    const std::string chlist = patched_exr(path("chlist.exr"), std::string("channels\0chlist\0", 16) + le32(73),
                                           std::string("channels\0chlist\0", 16) + le32(70));
    const std::string box = patched_exr(path("box.exr"), std::string("dataWindow\0box2i\0", 17) + le32(16),
                                        std::string("dataWindow\0box2i\0", 17) + le32(12));
    for (const std::string& f : {chlist, box})
        for (const std::string& e : {error_of([&] { comp::read(f); }), error_of([&] { comp::open_band_source(f); }),
                                     error_of([&] { comp::DeepReader r(f); }), error_of([&] { (void)comp::is_deep_exr(f); })})
            EXPECT_TRUE(has(e, f + ": EXR header attribute '")) << e;
    EXPECT_TRUE(has(error_of([&] { comp::read(chlist); }), "'channels' (chlist) declares 70 bytes but its value takes 73"));
    EXPECT_TRUE(has(error_of([&] { comp::read(box); }), "'dataWindow' (box2i) declares 12 bytes but its value takes 16"));
}

// A header naming an attribute twice means two files: OpenEXRCore keeps the first value, the
// C++ reader the last. exr_fuzz found a DWAA file (decoded by the C++ reader into band buffers
// sized by OpenEXRCore) whose second dataWindow was wider, and OpenEXR wrote past the band.
// Refused, whichever decoder the compression needs and whichever window comes first.
TEST_F(Hostile, AnExrHeaderNamingAnAttributeTwiceIsRefused) {
    for (const char* compression : {"dwaa", "none"})
        for (const bool wider_second : {true, false}) {
            const std::string f = path(std::string("twice-") + compression + (wider_second ? "-wider" : "-narrower") + ".exr");
            comp::WriteOptions options;
            options.compression = compression;
            comp::write(comp::Image(12, 9), f, options);
            std::string bytes = slurp(f);
            // screenWindowCenter and screenWindowWidth (67 bytes, adjacent) become a second
            // dataWindow and a float of the same total size: no offset moves.
            const std::size_t from = bytes.find(std::string("screenWindowCenter\0", 19));
            const std::size_t to = bytes.find(std::string("screenWindowWidth\0float\0", 24));
            ASSERT_NE(from, std::string::npos);
            ASSERT_EQ(to, from + 35);
            const std::string second = wider_second ? data_window_attribute(0, 0, 40, 8) : data_window_attribute(0, 0, 5, 8);
            std::string replacement = second + std::string("screenWindowWid\0float\0", 22) + le32(4) + le32(0x3f800000);
            ASSERT_EQ(replacement.size(), 67u);
            bytes.replace(from, replacement.size(), replacement);
            comp::test::write_text(f, bytes);
            for (const std::string& e : {error_of([&] { comp::read(f); }), error_of([&] { comp::open_band_source(f); })})
                EXPECT_TRUE(has(e, f + ": EXR header attribute 'dataWindow' appears twice in the header of part 0")) << e;
        }
}

// A binding to a deep EXR whose header no reader opens is refused naming the file and the
// attribute, before the script is checked (it used to be typed flat: "E206: flatten() needs a
// deep image"). deep_fuzz's regression seed.
TEST_F(HostileCli, ABindingWhoseExrHeaderIsRefusedNamesTheAttributeNotATypeError) {
    fs::copy_file(fs::path(COMP_SOURCE_DIR) / "tests" / "fuzz" / "seeds" / "deep" / "regress-chlist-past-its-size.exr",
                  path("d.exr"));
    expect_refused({"-e", "flatten(D over D)", "D=d.exr"}, "d.exr: EXR header attribute 'channels' (chlist) declares");
}

TEST_F(Hostile, TheLongestLegalOutputNameCanBeWritten) {
    const std::string name = std::string(245, 'n') + ".exr";  // 249 characters
    comp::write(comp::Image(2, 2), path(name));
    EXPECT_EQ(comp::read(path(name)).data().width(), 2);
    const std::string wide = std::string(80, 'a') + "\xc3\xa9" + std::string(160, 'b') + ".png";  // é where it is cut
    comp::WriteOptions png;
    comp::write(comp::Image(2, 2), path(wide), png);
    EXPECT_TRUE(fs::exists(path(wide)));
    for (const auto& entry : fs::directory_iterator(dir_))
        EXPECT_EQ(entry.path().string().find(".tmp"), std::string::npos) << entry.path();
}

TEST_F(Hostile, CompressionLevelsAreIntegersInRange) {
    for (const char* bad : {"zip:1e308", "zip:10", "zip:-1", "zip:4.5", "zips:x", "dwaa:inf", "dwab:1e308"}) {
        comp::WriteOptions o;
        o.compression = bad;
        const std::string e = error_of([&] { comp::write(comp::Image(1, 1), path("o.exr"), o); });
        EXPECT_TRUE(has(e, path("o.exr") + ": EXR compression '" + bad + "': level")) << e;
    }
    EXPECT_FALSE(fs::exists(path("o.exr")));
    comp::WriteOptions ok;
    ok.compression = "zip:9";
    comp::write(comp::Image(1, 1), path("o.exr"), ok);
    ok.compression = "dwaa:45";
    comp::write(comp::Image(1, 1), path("o.exr"), ok);
}

TEST_F(Hostile, AResultTooLargeToWalkIsRefusedBeforeTheFirstBand) {
    write_far_apart_pair(path("a.exr"), path("b.exr"));
    comp::Box far{-(1 << 29), -(1 << 29), 1 << 29, 1 << 29};
    std::string e = error_of([&] { comp::open_band_sink(path("out.exr"), comp::Box{0, 0, 1, 1}, far); });
    EXPECT_TRUE(has(e, path("out.exr") + ": the result's data window")) << e;
    EXPECT_TRUE(has(e, "1073741824 x 1073741824 pixels, more than the limit of 4294967296 output pixels")) << e;
    // stream() itself refuses too, for a sink of the caller's own.
    auto sa = comp::open_band_source(path("a.exr")), sb = comp::open_band_source(path("b.exr"));
    comp::Image band_a, band_b;
    comp::Graph g;
    comp::NodeId over = g.binary(comp::BinaryOp::Over, g.input_band(band_a, sa->data(), "A"), g.input_band(band_b, sb->data(), "B"));
    struct NoSink : comp::BandSink {
        void write(const comp::Image&) override { ADD_FAILURE() << "a band was written"; }
        void commit() override {}
    } sink;
    EXPECT_THROW(comp::stream(g, over, {{sa.get(), &band_a}, {sb.get(), &band_b}}, sink), comp::LimitError);
    EXPECT_FALSE(fs::exists(path("out.exr")));
}

TEST_F(HostileCli, ImageFilesThatLieOrBlockNameTheFile) {
    fifo("pipe.exr");
    expect_refused({"-e", "A", "A=pipe.exr"}, "pipe.exr: is a FIFO, not a regular file");  // the command's own check of its inputs
    patched_exr(path("big.exr"), data_window_attribute(0, 0, 0, 0), data_window_attribute(-(1 << 29), -(1 << 29), (1 << 29) - 1, (1 << 29) - 1));
    expect_refused({"-e", "A", "A=big.exr"}, "big.exr: the EXR header's data window");
    expect_refused({"-e", "A", "A=big.exr", "--save", "A=x.exr"}, "big.exr: ");
    comp::write(comp::Image(1, 1), path("one.exr"));
    // A bad option value is a usage error (exit 2, docs/cli.md), found before anything is written.
    comp::test::write_text(path("keep.exr"), "precious");
    CliResult r = comp({"-e", "A", "A=one.exr", "--compression", "zip:1e308", "-o", "keep.exr"});
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_TRUE(has(r.err, "keep.exr: EXR compression 'zip:1e308': level '1e308' is not an integer from 0 to 9")) << r.err;
    EXPECT_EQ(slurp(path("keep.exr")), "precious");
}

TEST_F(HostileCli, TwoFarApartLayersAreRefusedUpFrontWhenStreamed) {
    write_far_apart_pair(path("a.exr"), path("b.exr"));
    auto start = std::chrono::steady_clock::now();
    expect_refused({"-e", "A over B", "A=a.exr", "B=b.exr"},
                   "keep.exr: the result's data window [-536870912,536870912)x[-536870912,536870912) is 1073741824 x "
                   "1073741824 pixels, more than the limit of 4294967296 output pixels (raise it with COMP_MAX_OUTPUT_PIXELS)");
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(10));
    comp::write(comp::Image(64, 64), path("s.exr"));
    expect_refused({"-e", "A", "A=s.exr"}, "more than the limit of 100 output pixels", "COMP_MAX_OUTPUT_PIXELS=100");
    expect_refused({"-e", "A", "A=s.exr"}, "COMP_MAX_OUTPUT_PIXELS: 'lots' is not a positive whole number",
                   "COMP_MAX_OUTPUT_PIXELS=lots");
}

TEST_F(HostileCli, ATerminatedRunLeavesNoTemporary) {
    // An input big enough that writing it (float, zip at its slowest) takes a while.
    comp::Image big(2048, 2048);
    std::uint32_t state = 1;
    for (std::size_t i = 0; i < big.pixel_count() * 4; ++i) big.pixels()[i] = float((state = state * 1664525u + 1013904223u) >> 8);
    comp::WriteOptions none;
    none.compression = "none";
    comp::write(big, path("big.exr"), none);
    for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
        comp::test::write_text(path("keep.exr"), "precious");
        std::vector<std::string> args = {COMP_EXE, "-e", "A", "A=" + path("big.exr"), "-o", path("keep.exr"),
                                         "--data-type", "float", "--compression", "zip:9"};
        std::vector<char*> argv;
        for (auto& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        pid_t pid = 0;
        ASSERT_EQ(posix_spawn(&pid, COMP_EXE, nullptr, nullptr, argv.data(), environ), 0);
        bool saw_temporary = false;
        for (int i = 0; i < 20000 && !saw_temporary; ++i) {  // up to 20 s
            for (const auto& entry : fs::directory_iterator(dir_))
                saw_temporary = saw_temporary || entry.path().filename().string().find(".tmp") != std::string::npos;
            if (!saw_temporary) ::usleep(1000);
        }
        EXPECT_TRUE(saw_temporary) << "comp finished before the signal: make the job longer";
        ::kill(pid, sig);
        int status = 0;
        ASSERT_EQ(::waitpid(pid, &status, 0), pid);
        EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << status;
        EXPECT_EQ(slurp(path("keep.exr")), "precious");
        for (const auto& entry : fs::directory_iterator(dir_))
            EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
    }
}

TEST_F(Hostile, TheExrBandSourceAloneNeverBlocksOnAFifo) {
    std::string pipe = fifo("pipe.exr");
    auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(comp::open_exr_band_source(pipe), nullptr);  // not an EXR: the caller decides
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

// ---- Deep EXRs: the header and the sample counts held to the file's size (found by deep_fuzz)

namespace {

// A valid deep EXR of one pixel holding one sample (no compression: R, G, B, A half, Z and
// ZBack float, so the file ends with the pixel's 4-byte count and its 16 bytes of sample).
std::string one_sample_deep(const std::string& path) {
    comp::DeepImage d(comp::Box{0, 0, 1, 1}, comp::Box{0, 0, 1, 1}, {1});
    d.all_samples()[0] = comp::DeepSample{0.5f, 0.5f, 0.5f, 0.5f, 1.f, 1.f};
    comp::write_deep(d, path, "half", "none");
    return path;
}

}  // namespace

TEST_F(Hostile, ADeepExrDeclaringMorePixelsThanItsSizeCanHoldIsRefusedBeforeItsCounts) {
    // 300,000 x 1 pixels in one chunk: the chunk table fits, the 1.2 MB of counts cannot.
    std::string bytes = slurp(one_sample_deep(path("wide.exr")));
    const std::size_t at = bytes.find(data_window_attribute(0, 0, 0, 0));
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at, data_window_attribute(0, 0, 0, 0).size(), data_window_attribute(0, 0, 299999, 0));
    comp::test::write_text(path("wide.exr"), bytes);
    const std::string e = error_of([&] { comp::read_deep(path("wide.exr")); });
    EXPECT_TRUE(has(e, path("wide.exr") + ": the deep EXR's data window declares 300000 pixels, whose sample counts")) << e;
    EXPECT_TRUE(has(e, "at its compression's best ratio (1 to 1)")) << e;
}

// The scanline reader on OpenEXRCore (deep_core.cpp) checks each chunk's count table: the
// running totals of a row must not fall (OpenEXR itself only checks their sum).
TEST_F(Hostile, ADeepExrWhoseCountsAreNotRunningTotalsIsRefusedNamingTheChunk) {
    comp::DeepImage d(comp::Box{0, 0, 2, 1}, comp::Box{0, 0, 2, 1}, {1, 1});
    for (comp::DeepSample& x : d.all_samples()) x = comp::DeepSample{0.5f, 0.5f, 0.5f, 0.5f, 1.f, 1.f};
    comp::write_deep(d, path("falls.exr"), "half", "none");
    std::string bytes = slurp(path("falls.exr"));
    const std::size_t at = bytes.rfind(le32(1) + le32(2));  // the row's running totals
    ASSERT_NE(at, std::string::npos);
    bytes.replace(at, 8, le32(2) + le32(1));  // 2 then 1: the second pixel would have -1 samples
    comp::test::write_text(path("falls.exr"), bytes);
    const std::string e = error_of([&] { comp::read_deep(path("falls.exr")); });
    EXPECT_TRUE(has(e, path("falls.exr") + ": the deep EXR's chunk 0 is corrupt: its sample counts are not running totals"))
        << e;
}

// Every byte of a ZIPS deep file's last chunk (its zlib streams) changed in turn: each read
// ends in the image or in an error naming the file, never a crash, and some of the errors
// come from the reader's own chunk checks (deep_core.cpp), not only from OpenEXR's.
TEST_F(Hostile, EveryByteOfADeepZipsChunkCorruptedGivesAnErrorNamingTheFile) {
    std::vector<std::uint32_t> counts;
    for (int i = 0; i < 24; ++i) counts.push_back(std::uint32_t(i % 3));
    comp::DeepImage d(comp::Box{0, 0, 6, 4}, comp::Box{0, 0, 6, 4}, counts);
    float v = 0.01f;
    for (comp::DeepSample& x : d.all_samples()) {
        x = comp::DeepSample{v, v, v, 2 * v, 1.f + v, 1.f + v};
        v += 0.01f;
    }
    comp::write_deep(d, path("good.exr"), "float", "zips");
    const std::string good = slurp(path("good.exr"));
    int errors = 0, by_the_chunk_checks = 0;
    const std::size_t first = good.size() > 120 ? good.size() - 120 : 0;
    for (std::size_t i = first; i < good.size(); ++i) {
        std::string bytes = good;
        bytes[i] = char(bytes[i] ^ 0x5a);
        comp::test::write_text(path("bad.exr"), bytes);
        try {
            comp::DeepReader reader(path("bad.exr"));
            (void)reader.read_rows(0, 4);
        } catch (const comp::Error& e) {
            ++errors;
            const std::string m = e.what();
            EXPECT_TRUE(has(m, path("bad.exr"))) << "byte " << i << ": " << m;
            by_the_chunk_checks += has(m, "chunk");
        }
    }
    EXPECT_GT(errors, 0);
    EXPECT_GT(by_the_chunk_checks, 0) << "none of the " << errors << " errors came from the chunk checks";
}

// Every byte of a flat ZIP file's last 200 bytes (the end of its first chunk's zlib stream
// and all of the last chunk) changed in turn, in float and in half: the reader's own ZIP
// step (exr_zip.cpp, which sums, interleaves and scatters a chunk's lines straight into the
// image) ends each read in the image or in an error naming the file, never a crash.
TEST_F(Hostile, EveryByteOfAFlatZipChunkCorruptedGivesAnErrorNamingTheFile) {
    comp::Image img(comp::Box{0, 0, 13, 20}, comp::Box{0, 0, 13, 20}, comp::Init::Zero);  // chunks of 16 and 4 rows
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 13; ++x) img.set(x, y, {0.01f * float(x), 0.02f * float(y), 0.5f, 1.f});
    for (const char* type : {"float", "half"}) {
        comp::WriteOptions o;
        o.data_type = type;
        o.compression = "zip";
        comp::write(img, path("good.exr"), o);
        const std::string good = slurp(path("good.exr"));
        int errors = 0;
        for (std::size_t i = good.size() > 200 ? good.size() - 200 : 0; i < good.size(); ++i) {
            std::string bytes = good;
            bytes[i] = char(bytes[i] ^ 0x5a);
            comp::test::write_text(path("bad.exr"), bytes);
            try {
                (void)comp::read(path("bad.exr"));
            } catch (const comp::Error& e) {
                ++errors;
                EXPECT_TRUE(has(e.what(), path("bad.exr"))) << type << " byte " << i << ": " << e.what();
            }
        }
        EXPECT_GT(errors, 0) << type;
    }
}

// The chunk's count becomes 10^8 (2.4 GB of samples in a file of a few hundred bytes), and
// its unpacked size 1.6 GB to agree, which is all OpenEXR checks a chunk's counts against.
TEST_F(Hostile, ADeepExrWhoseCountsDeclareMoreSamplesThanItsSizeIsRefusedBeforeTheSamples) {
    std::string bytes = slurp(one_sample_deep(path("many.exr")));
    // The file ends with the chunk: y, packed count table and packed and unpacked sample
    // sizes (8 bytes each), the count table (one cumulative count), the 16 bytes of sample.
    const std::size_t counts = bytes.size() - 20, unpacked = counts - 8;
    ASSERT_EQ(bytes.substr(counts, 4), le32(1));
    ASSERT_EQ(bytes.substr(unpacked, 8), le32(16) + le32(0));
    bytes.replace(counts, 4, le32(100000000));
    bytes.replace(unpacked, 8, le32(1600000000) + le32(0));
    comp::test::write_text(path("many.exr"), bytes);
    const std::string e = error_of([&] { comp::read_deep(path("many.exr")); });
    EXPECT_TRUE(has(e, path("many.exr") + ": ")) << e;
    EXPECT_TRUE(has(e, "100000000 samples of 16 bytes, more than a file of")) << e;
}
