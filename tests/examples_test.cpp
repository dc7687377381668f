// The examples in examples/NN-name/, run through the `comp` command (COMP_EXE) at a small
// size and compared with stored references in tests/data/examples/, plus the claim each
// example makes, checked on its own pixels; and examples/07-cpp-api built against an
// installed comp with find_package(comp).
//
// Small size: each example folder is copied to COMP_BINARY_DIR/examples_test/<name> and every
// scene file's "image" is scaled to the test width (height in proportion), with at most 4
// samples per pixel. The scripts themselves are run unchanged.
//
// Tolerance: kTolerance = 1e-4, the largest absolute difference allowed in any channel of
// any pixel (linear float; references are float EXR, so storing them loses nothing). The
// renderer and the compositor are deterministic (fixed sample patterns, results independent
// of thread count, no FMA contraction), so on one machine the difference is 0; the bound
// leaves room for last-bit differences of libm (sin, cos, pow in lighting) between systems,
// which are ~1e-7 relative, and is still 40 times smaller than one 8-bit step (1/255), so
// any visible change fails.
//
// Regenerating the references after an intended change (then look at them, and commit):
//     COMP_UPDATE_EXAMPLE_REFERENCES=1 ctest --test-dir build -R '^Examples\.'
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "comp/composite.h"
#include "comp/io.h"
#include "comp/version.h"
#include "support/compare.h"
#include "support/files.h"

namespace fs = std::filesystem;

namespace {

constexpr float kTolerance = 1e-4f;

const fs::path kSource = COMP_SOURCE_DIR;
const fs::path kBinary = COMP_BINARY_DIR;
const fs::path kReferences = kSource / "tests" / "data" / "examples";

using comp::test::max_abs_error;
using comp::test::quote;
using comp::test::run;
using comp::test::slurp;

// Runs `comp ARGS`; fails the test (with comp's output) unless it exits 0.
void run_comp(const std::string& args, const fs::path& work) {
    const fs::path log = work / "comp.log";
    const int status = run(quote(COMP_EXE) + " " + args, log);
    ASSERT_EQ(status, 0) << "comp " << args << "\n" << slurp(log);
}

// Copies examples/<name> to a fresh folder and shrinks its scenes to `width` pixels across.
fs::path stage(const std::string& name, int width) {
    const fs::path work = kBinary / "examples_test" / name;
    fs::remove_all(work);
    fs::create_directories(work.parent_path());
    fs::copy(kSource / "examples" / name, work, fs::copy_options::recursive);
    for (const auto& entry : fs::directory_iterator(work)) {
        if (entry.path().extension() != ".json") continue;
        nlohmann::json scene = nlohmann::json::parse(slurp(entry.path()));
        const nlohmann::json image = scene.value("image", nlohmann::json::object());
        const int w = image.value("width", 256), h = image.value("height", 256);  // the format's defaults
        scene["image"] = {{"width", width}, {"height", int(std::lround(double(h) * width / w))}};
        if (scene.value("samples", 1) > 4) scene["samples"] = 4;
        std::ofstream(entry.path()) << scene.dump(1);
    }
    return work;
}

// Compares an output with tests/data/examples/<reference>, or replaces the reference when
// COMP_UPDATE_EXAMPLE_REFERENCES is set.
void expect_matches_reference(const fs::path& output, const std::string& reference) {
    const fs::path ref = kReferences / reference;
    const comp::Image image = comp::read(output.string());
    if (std::getenv("COMP_UPDATE_EXAMPLE_REFERENCES")) {
        fs::create_directories(kReferences);
        comp::WriteOptions options;
        options.data_type = "float";
        options.compression = "zip";
        comp::write(image, ref.string(), options);
        std::cout << "updated " << ref << "\n";
        return;
    }
    ASSERT_TRUE(fs::exists(ref)) << ref << " is missing; see the top of examples_test.cpp";
    const comp::Image expected = comp::read(ref.string());
    EXPECT_LE(max_abs_error(image, expected), kTolerance) << output << " differs from " << ref;
}

// Straight colour and alpha to a premultiplied pixel.
comp::Pixel premultiplied(float r, float g, float b, float a) { return {a * r, a * g, a * b, a}; }
comp::Pixel over(const comp::Pixel& a, const comp::Pixel& b) {
    comp::Pixel o;
    for (int c = 0; c < 4; ++c) o[c] = a[c] + (1 - a[3]) * b[c];
    return o;
}

void expect_pixel_near(const comp::Pixel& got, const comp::Pixel& want, float tolerance, const std::string& what) {
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[c], want[c], tolerance) << what << ", channel " << c;
}

}  // namespace

// 01: the sheet is 4x4 cells (32 px at width 128); check the operators' formulas by hand at
// a pixel well inside both A and B (and inside A only) of a few cells, on the sheet before
// the checkerboard.
TEST(Examples, Operators) {
    const fs::path work = stage("01-operators", 128);
    run_comp(quote((work / "operators.comp").string()) + " --data-type float --save Sheet=" +
             quote((work / "sheet.exr").string()) + " -o " + quote((work / "operators.exr").string()),
         work);
    expect_matches_reference(work / "operators.exr", "01-operators.exr");

    const comp::Image sheet = comp::read((work / "sheet.exr").string());
    const comp::Pixel A = premultiplied(1.0f, 0.15f, 0.05f, 0.8f), B = premultiplied(0.1f, 0.3f, 1.0f, 0.7f);
    // World (x + 0.52, y + 0.48) of cell (x, y) is inside both; (x + 0.25, y + 0.7) in A only.
    auto both = [&](int k) { return sheet.at((k % 4) * 32 + 16, (k / 4) * 32 + 16); };
    auto a_only = [&](int k) { return sheet.at((k % 4) * 32 + 8, (k / 4) * 32 + 9); };
    const float aA = A[3], aB = B[3];
    comp::Pixel want;
    expect_pixel_near(both(0), {0, 0, 0, 0}, 1e-6f, "clear");
    expect_pixel_near(both(3), over(A, B), 1e-5f, "A over B");
    expect_pixel_near(both(4), over(B, A), 1e-5f, "A under B");
    for (int c = 0; c < 4; ++c) want[c] = aB * A[c];
    expect_pixel_near(both(5), want, 1e-5f, "A in B");
    for (int c = 0; c < 4; ++c) want[c] = (1 - aB) * A[c];
    expect_pixel_near(both(7), want, 1e-5f, "A out B");
    for (int c = 0; c < 4; ++c) want[c] = aB * A[c] + (1 - aA) * B[c];
    expect_pixel_near(both(9), want, 1e-5f, "A atop B");
    for (int c = 0; c < 4; ++c) want[c] = (1 - aB) * A[c] + (1 - aA) * B[c];
    expect_pixel_near(both(11), want, 1e-5f, "A xor B");
    for (int c = 0; c < 4; ++c) want[c] = A[c] + B[c];
    expect_pixel_near(both(12), want, 1e-5f, "A plus B");
    expect_pixel_near(both(13), over({A[0] / 2, A[1] / 2, A[2] / 2, aA}, B), 1e-5f, "darken(A, .5) over B");
    expect_pixel_near(both(14), over({A[0] / 2, A[1] / 2, A[2] / 2, aA / 2}, B), 1e-5f, "dissolve(A, .5) over B");
    expect_pixel_near(both(15), over({A[0], A[1], A[2], aA / 2}, B), 1e-5f, "opaque(A, .5) over B");
    expect_pixel_near(a_only(6), {0, 0, 0, 0}, 1e-6f, "dst_in outside B");
    expect_pixel_near(a_only(10), A, 1e-5f, "dst_atop keeps A outside B");
}

// 02: back to front with over and front to back with under are the same picture. Float
// rounding could differ in the last bits (the two orders round different partial sums),
// so the bound is 4 ulp of 1.0 (4.8e-7); here it is 1 ulp (1.2e-7).
TEST(Examples, Blending) {
    const fs::path work = stage("02-blending", 128);
    run_comp(quote((work / "blending.comp").string()) + " --data-type float" + " --save BackToFront=" +
             quote((work / "btf.exr").string()) + " --save FrontToBack=" + quote((work / "ftb.exr").string()) +
             " -o " + quote((work / "blending.exr").string()),
         work);
    expect_matches_reference(work / "blending.exr", "02-blending.exr");

    const comp::Image btf = comp::read((work / "btf.exr").string()), ftb = comp::read((work / "ftb.exr").string());
    const float diff = max_abs_error(btf, ftb);
    std::cout << "max |back to front - front to back| = " << diff << "\n";
    EXPECT_LE(diff, 4 * 1.1920929e-7f);
    // The split-screen result is each half of those.
    const comp::Image split = comp::read((work / "blending.exr").string());
    EXPECT_LE(max_abs_error(split, btf), 4 * 1.1920929e-7f);

    // By hand, at world (1.5, 1.5) (pixel (83, 44) at 12.8 px per unit), where grey, blue,
    // red and yellow overlap, away from the cross: grey, then each layer over it.
    comp::Pixel want = premultiplied(0.15f, 0.15f, 0.15f, 1.0f);
    want = over(premultiplied(0.259f, 0.259f, 0.435f, 0.8f), want);
    want = over(premultiplied(1.0f, 0.2f, 0.0f, 0.55f), want);
    want = over(premultiplied(1.0f, 1.0f, 0.2f, 0.3f), want);
    expect_pixel_near(btf.at(83, 44), want, 1e-5f, "all four layers");
}

// 03: the README's first command, exactly, from the repository root at full size; then the
// small version against its reference, and the point of 'BFire out Planet': the back fire
// is partly hidden by the planet and partly sticks out past its rim.
TEST(Examples, PlanetReadmeCommand) {
    const fs::path work = kBinary / "examples_test" / "readme";
    fs::remove_all(work);
    fs::create_directories(work);
    const fs::path png = work / "planet.png";
    const int status = run("cd " + quote(kSource.string()) + " && " + quote(COMP_EXE) +
                               " examples/03-planet/planet.comp -o " + quote(png.string()),
                           work / "comp.log");
    ASSERT_EQ(status, 0) << slurp(work / "comp.log");
    const comp::Image image = comp::read(png.string());
    EXPECT_EQ(image.display(), (comp::Box{0, 0, 512, 512}));
    // The star field has an opaque backdrop: the picture is opaque everywhere.
    float min_alpha = 1;
    for (int y = 0; y < 512; ++y)
        for (int x = 0; x < 512; ++x) min_alpha = std::min(min_alpha, image.at(x, y)[3]);
    EXPECT_EQ(min_alpha, 1.0f);
    // It is the README's picture, code for code.
    EXPECT_TRUE(comp::test::same_bits(image, comp::read((kSource / "docs" / "images" / "03-planet.png").string())))
        << "docs/images/03-planet.png is stale: run examples/make-doc-images.sh";
}

// The pictures of docs/examples.md that are one output of comp (not a layout by oiiotool) are
// what this comp makes of the example at full size, code for code, so a picture cannot go
// stale (examples/make-doc-images.sh writes them; 03 is checked by PlanetReadmeCommand).
TEST(Examples, DocPicturesAreWhatCompMakes) {
    const fs::path work = kBinary / "examples_test" / "doc-pictures";
    fs::remove_all(work);
    fs::create_directories(work);
    for (const auto& [script, picture] : std::vector<std::pair<std::string, std::string>>{
             {"02-blending/blending.comp", "02-blending.png"}, {"05-shadow/shadow.comp", "05-shadow-comp.png"}}) {
        const fs::path png = work / picture;
        const int status = run("cd " + quote(kSource.string()) + " && " + quote(COMP_EXE) + " examples/" + script +
                                   " -o " + quote(png.string()),
                               work / "comp.log");
        ASSERT_EQ(status, 0) << slurp(work / "comp.log");
        EXPECT_TRUE(comp::test::same_bits(comp::read(png.string()),
                                          comp::read((kSource / "docs" / "images" / picture).string())))
            << "docs/images/" << picture << " is stale: run examples/make-doc-images.sh";
    }
}

TEST(Examples, Planet) {
    const fs::path work = stage("03-planet", 128);
    run_comp(quote((work / "planet.comp").string()) + " --data-type float --save BFire=" +
             quote((work / "bfire.exr").string()) + " --save Planet=" + quote((work / "planet-layer.exr").string()) +
             " -o " + quote((work / "planet.exr").string()),
         work);
    expect_matches_reference(work / "planet.exr", "03-planet.exr");

    const comp::Image bfire = comp::read((work / "bfire.exr").string());
    const comp::Image planet = comp::read((work / "planet-layer.exr").string());
    double hidden = 0, outside = 0;  // the back fire's light behind the planet, and past it
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x) {
            const float light = bfire.at(x, y)[0], a = planet.at(x, y)[3];
            if (a == 1) hidden += light;
            if (a == 0) outside += light;
        }
    EXPECT_GT(hidden, 1.0) << "BFire should pass behind the planet";
    EXPECT_GT(outside, 1.0) << "BFire should stick out past the planet's rim";
}

// 04: the lecture's scene, whose objects do not interpenetrate, gives the same picture
// sorted and order independent (bound 1e-5: both composite the same fragments in the same
// order here, so it is 0, but OIT keeps them per sample rather than per object, which a
// change in either path may round differently); the crossing cube differs a lot. Only the
// sorted picture has a reference: the order-independent one is checked against it.
TEST(Examples, Transparency) {
    const fs::path work = stage("04-transparency", 96);
    for (const std::string name : {"transparency", "crossing"}) {
        run_comp(quote((work / (name + ".comp")).string()) + " --data-type float --save OrderIndependent=" +
                 quote((work / (name + "-oit.exr")).string()) + " -o " + quote((work / (name + ".exr")).string()),
             work);
    }
    expect_matches_reference(work / "transparency.exr", "04-transparency.exr");

    const float lecture = max_abs_error(comp::read((work / "transparency.exr").string()),
                                        comp::read((work / "transparency-oit.exr").string()));
    const float crossing = max_abs_error(comp::read((work / "crossing.exr").string()),
                                         comp::read((work / "crossing-oit.exr").string()));
    std::cout << "max |sorted - order independent|: lecture " << lecture << ", crossing " << crossing << "\n";
    EXPECT_LE(lecture, 1e-5f);
    EXPECT_GT(crossing, 0.1f);
}

// 05: the script's composite is the eager API's Object over (Shadow over Plate) of its own
// saved layers, exactly; and the shadow darkens the plate somewhere.
TEST(Examples, Shadow) {
    const fs::path work = stage("05-shadow", 96);
    run_comp(quote((work / "shadow.comp").string()) + " --data-type float" + " --save Object=" +
             quote((work / "object.exr").string()) + " --save Shadow=" + quote((work / "shadow-layer.exr").string()) +
             " --save Plate=" + quote((work / "plate.exr").string()) + " -o " +
             quote((work / "shadow.exr").string()),
         work);
    expect_matches_reference(work / "shadow.exr", "05-shadow.exr");

    const comp::Image object = comp::read((work / "object.exr").string());
    const comp::Image shadow = comp::read((work / "shadow-layer.exr").string());
    const comp::Image plate = comp::read((work / "plate.exr").string());
    const comp::Image result = comp::read((work / "shadow.exr").string());
    EXPECT_EQ(max_abs_error(result, comp::over(object, comp::over(shadow, plate))), 0.0f);
    float darkest = 0;  // the most light the shadow takes where the cube does not cover
    for (int y = 0; y < result.display().y1; ++y)
        for (int x = 0; x < result.display().x1; ++x)
            if (object.at(x, y)[3] == 0) darkest = std::max(darkest, shadow.at(x, y)[3]);
    EXPECT_GT(darkest, 0.3f);
}

// 06: 48 frames; frame 1 is D, frame 48 is S, frame 24 is dissolve(S, 23/47) plus
// dissolve(D, 24/47) by the eager API.
TEST(Examples, Transition) {
    const fs::path work = stage("06-transition", 96);
    run_comp(quote((work / "transition.comp").string()) + " --data-type float --frames 1-48 --save S=" +
             quote((work / "s.####.exr").string()) + " --save D=" + quote((work / "d.####.exr").string()) +
             " -o " + quote((work / "transition.####.exr").string()),
         work);
    for (int f = 1; f <= 48; ++f) {
        char name[32];
        std::snprintf(name, sizeof name, "transition.%04d.exr", f);
        ASSERT_TRUE(fs::exists(work / name)) << name;
    }
    expect_matches_reference(work / "transition.0024.exr", "06-transition-0024.exr");
    const comp::Image s = comp::read((work / "s.0001.exr").string()), d = comp::read((work / "d.0001.exr").string());
    EXPECT_EQ(max_abs_error(comp::read((work / "transition.0001.exr").string()), d), 0.0f);
    EXPECT_EQ(max_abs_error(comp::read((work / "transition.0048.exr").string()), s), 0.0f);
    const float t = float((24.0 - 1) / 47);
    const comp::Image want = comp::plus(comp::dissolve(s, t), comp::dissolve(d, float(1 - (24.0 - 1) / 47)));
    EXPECT_LE(max_abs_error(comp::read((work / "transition.0024.exr").string()), want), 1e-6f);
}

// 09: deep compositing. The result matches its reference; with one sample per pixel (so
// that no pixel's samples see different surfaces) the deep merge of the separately rendered
// objects is the order-independent render of both together within 1e-5, while flat over in
// either order is far off; and the holdout removes what the plate hides, and only that.
TEST(Examples, Deep) {
    const fs::path work = stage("09-deep", 96);
    run_comp(quote((work / "deep.comp").string()) + " --data-type float -o " + quote((work / "deep.exr").string()), work);
    expect_matches_reference(work / "deep.exr", "09-deep.exr");

    nlohmann::json scene = nlohmann::json::parse(slurp(work / "deep.json"));
    scene["samples"] = 1;
    std::ofstream(work / "deep.json") << scene.dump(1);
    std::string saves;
    for (const char* name : {"Together", "FlatOver", "FlatUnder", "Merged", "HeldOut"})
        saves += std::string(" --save ") + name + "=" + quote((work / (std::string(name) + ".exr")).string());
    run_comp(quote((work / "deep.comp").string()) + " --data-type float" + saves + " -o " +
                 quote((work / "one-sample.exr").string()),
             work);
    auto saved = [&](const char* name) { return comp::read((work / (std::string(name) + ".exr")).string()); };
    const comp::Image together = saved("Together"), merged = saved("Merged"), held = saved("HeldOut");
    const float deep = max_abs_error(merged, together), flat_over = max_abs_error(saved("FlatOver"), together),
                flat_under = max_abs_error(saved("FlatUnder"), together);
    std::cout << "max |composite - rendered together|: deep merge " << deep << ", flat over " << flat_over
              << ", flat under " << flat_under << "\n";
    EXPECT_LE(deep, 1e-5f);
    EXPECT_GT(flat_over, 0.1f);
    EXPECT_GT(flat_under, 0.1f);
    int hidden = 0, kept = 0;
    const comp::Box frame = merged.display();
    for (int y = frame.y0; y < frame.y1; ++y)
        for (int x = frame.x0; x < frame.x1; ++x) {
            const float a = merged.at(x, y)[3], h = held.at(x, y)[3];
            EXPECT_LE(h, a + 1e-6f) << x << "," << y;
            if (a > 0.5f && h < 1e-6f) ++hidden;
            if (a > 0.5f && std::abs(h - a) < 1e-6f) ++kept;
        }
    EXPECT_GT(hidden, 50);
    EXPECT_GT(kept, 50);
}

// 08: the Python example, run by the interpreter the module was built for with the module
// from the build tree; and its claim: the sky made in numpy shows unchanged where no
// rendered layer covers it (the top and bottom rows at the left edge).
TEST(Examples, Python) {
#ifndef COMP_PYTHON_EXE
    GTEST_SKIP() << "the Python module is not built (COMP_PYTHON is OFF)";
#else
    const fs::path work = stage("08-python", 128);
    const fs::path out = work / "python.exr";
    const int status = run("PYTHONPATH=" + quote(COMP_PYTHON_PATH) + " " + quote(COMP_PYTHON_EXE) + " " +
                               quote((work / "composite.py").string()) + " --data-type float -o " + quote(out.string()),
                           work / "python.log");
    ASSERT_EQ(status, 0) << slurp(work / "python.log");
    expect_matches_reference(out, "08-python.exr");
    const comp::Image image = comp::read(out.string());
    const int bottom = image.display().y1 - 1;
    expect_pixel_near(image.at(0, 0), {0.02f, 0.05f, 0.25f, 1}, 1e-6f, "the sky at the top");
    expect_pixel_near(image.at(0, bottom), {0.9f, 0.45f, 0.15f, 1}, 1e-6f, "the sky at the horizon");
#endif
}

// 07: install comp, build examples/07-cpp-api against it with find_package(comp), and run
// it on two small files written here.
namespace {
// A value of this build's CMakeCache.txt ("" when absent), so the example is configured with
// the same cmake and compiler as comp itself.
std::string cache_value(const std::string& key) {
    std::ifstream in(kBinary / "CMakeCache.txt");
    for (std::string line; std::getline(in, line);) {
        if (line.rfind(key + ":", 0) != 0) continue;
        const auto eq = line.find('=');
        if (eq != std::string::npos) return line.substr(eq + 1);
    }
    return "";
}
}  // namespace

TEST(Examples, CppApiAgainstInstalledComp) {
    const fs::path work = kBinary / "examples_test" / "07-cpp-api";
    fs::remove_all(work);
    fs::create_directories(work);
    std::string cmake = cache_value("CMAKE_COMMAND");
    if (cmake.empty()) cmake = "cmake";
    const std::string cxx = cache_value("CMAKE_CXX_COMPILER");
    const fs::path prefix = work / "prefix", build = work / "build";

    ASSERT_EQ(run(quote(cmake) + " --install " + quote(kBinary.string()) + " --prefix " + quote(prefix.string()),
                  work / "install.log"),
              0)
        << slurp(work / "install.log");
    std::string libdir = cache_value("CMAKE_INSTALL_LIBDIR");
    if (libdir.empty()) libdir = "lib";
    ASSERT_TRUE(fs::exists(prefix / libdir / "cmake" / "comp" / "compConfig.cmake")) << slurp(work / "install.log");
    ASSERT_EQ(run(quote(cmake) + " -S " + quote((kSource / "examples" / "07-cpp-api").string()) + " -B " +
                      quote(build.string()) + " -DCMAKE_PREFIX_PATH=" + quote(prefix.string()) +
                      (cxx.empty() ? "" : " -DCMAKE_CXX_COMPILER=" + quote(cxx)),
                  work / "configure.log"),
              0)
        << slurp(work / "configure.log");
    ASSERT_EQ(run(quote(cmake) + " --build " + quote(build.string()), work / "build.log"), 0)
        << slurp(work / "build.log");

    // fg: a half-transparent red pixel and a transparent one; bg: opaque blue everywhere.
    comp::Image fg(2, 1), bg(2, 1);
    fg.set(0, 0, {0.5f, 0, 0, 0.5f});
    fg.set(1, 0, {0, 0, 0, 0});
    bg.set(0, 0, {0, 0, 1, 1});
    bg.set(1, 0, {0, 0, 1, 1});
    const fs::path a = work / "fg.exr", b = work / "bg.exr", out = work / "out.exr";
    comp::WriteOptions as_float;
    as_float.data_type = "float";
    comp::write(fg, a.string(), as_float);
    comp::write(bg, b.string(), as_float);
    ASSERT_EQ(run(quote((build / "over").string()) + " " + quote(a.string()) + " " + quote(b.string()) + " " +
                      quote(out.string()),
                  work / "over.log"),
              0)
        << slurp(work / "over.log");
    // EXR is half by default: 0.5 and 1 are exact in half.
    const comp::Image o = comp::read(out.string());
    expect_pixel_near(o.at(0, 0), {0.5f, 0, 0.5f, 1}, 0, "red over blue");
    expect_pixel_near(o.at(1, 0), {0, 0, 1, 1}, 0, "nothing over blue");
    // PNG (8-bit sRGB, straight alpha) goes through the OpenImageIO module that libcomp
    // loads from its own folder: this checks that it is installed beside it. Red at alpha
    // 0.5 is stored as 128/255; over opaque blue that is (128/255, 0, 127/255, 1), within
    // the 8-bit and sRGB rounding of the files.
    const fs::path pa = work / "fg.png", pb = work / "bg.png", pout = work / "out.png";
    comp::write(fg, pa.string());
    comp::write(bg, pb.string());
    ASSERT_EQ(run(quote((build / "over").string()) + " " + quote(pa.string()) + " " + quote(pb.string()) + " " +
                      quote(pout.string()),
                  work / "over-png.log"),
              0)
        << slurp(work / "over-png.log");
    const comp::Image p = comp::read(pout.string());
    expect_pixel_near(p.at(0, 0), {128 / 255.f, 0, 127 / 255.f, 1}, 2 / 255.f, "red over blue, PNG");
    expect_pixel_near(p.at(1, 0), {0, 0, 1, 1}, 0, "nothing over blue, PNG");
    // script (comp::expressions): the same composite as a script gives the same bits.
    const fs::path sout = work / "script.exr";
    ASSERT_EQ(run(quote((build / "script").string()) + " 'FG over BG' " + quote(sout.string()) + " FG=" +
                      quote(a.string()) + " BG=" + quote(b.string()),
                  work / "script.log"),
              0)
        << slurp(work / "script.log");
    EXPECT_TRUE(comp::test::same_bits(comp::read(sout.string()), o));
    EXPECT_EQ(run(quote((build / "script").string()) + " 'FG ovre BG' " + quote(sout.string()) + " FG=" +
                      quote(a.string()) + " BG=" + quote(b.string()),
                  work / "script-error.log"),
              2);
    EXPECT_NE(slurp(work / "script-error.log").find("did you mean 'over'?"), std::string::npos)
        << slurp(work / "script-error.log");
    // A usage error is exit status 2, a missing file 1.
    EXPECT_EQ(run(quote((build / "over").string()), work / "usage.log"), 2);
    EXPECT_EQ(run(quote((build / "over").string()) + " nope.exr " + quote(b.string()) + " " + quote(out.string()),
                  work / "missing.log"),
              1);
}

// The installed tree beside the CMake package: the pkg-config files (07's programs built and
// run through them, relocated: the prefix is not the configured one), the version header,
// the man page, the bash completion and the docs --help names.
TEST(Examples, CppApiThroughPkgConfigAndTheInstalledFiles) {
    const fs::path work = kBinary / "examples_test" / "pkg-config";
    fs::remove_all(work);
    fs::create_directories(work);
    std::string cmake = cache_value("CMAKE_COMMAND");
    if (cmake.empty()) cmake = "cmake";
    std::string cxx = cache_value("CMAKE_CXX_COMPILER");
    if (cxx.empty()) cxx = "c++";
    std::string libdir = cache_value("CMAKE_INSTALL_LIBDIR");
    if (libdir.empty()) libdir = "lib";
    const fs::path prefix = work / "prefix";
    ASSERT_EQ(run(quote(cmake) + " --install " + quote(kBinary.string()) + " --prefix " + quote(prefix.string()),
                  work / "install.log"),
              0)
        << slurp(work / "install.log");
    for (const fs::path& file : {prefix / libdir / "pkgconfig" / "comp.pc", prefix / libdir / "pkgconfig" / "comp-raster.pc",
                                 prefix / libdir / "pkgconfig" / "comp-expressions.pc", prefix / "include" / "comp" / "version.h",
                                 prefix / "share" / "man" / "man1" / "comp.1",
                                 prefix / "share" / "bash-completion" / "completions" / "comp",
                                 prefix / "share" / "doc" / "comp" / "cli.md", prefix / "share" / "doc" / "comp" / "language.md"})
        EXPECT_TRUE(fs::exists(file)) << file << " is not installed";

    const std::string env = "PKG_CONFIG_PATH=" + quote((prefix / libdir / "pkgconfig").string()) + " ";
    const fs::path example = kSource / "examples" / "07-cpp-api";
    for (const auto& [program, package] : std::vector<std::pair<std::string, std::string>>{
             {"over", "comp"}, {"script", "comp-expressions"}}) {
        ASSERT_EQ(run(env + "pkg-config --modversion " + package, work / (package + ".version")), 0)
            << slurp(work / (package + ".version"));
        EXPECT_EQ(slurp(work / (package + ".version")), std::string(comp::version()) + "\n");
        const std::string compile = quote(cxx) + " -std=c++20 " + quote((example / (program + ".cpp")).string()) +
                                    " -o " + quote((work / program).string()) + " $(" + env + "pkg-config --cflags --libs " +
                                    package + ")";
        ASSERT_EQ(run(compile, work / (program + ".build.log")), 0) << compile << "\n" << slurp(work / (program + ".build.log"));
    }
    comp::Image fg(2, 1), bg(2, 1);
    fg.set(0, 0, {0.5f, 0, 0, 0.5f});
    bg.set(0, 0, {0, 0, 1, 1});
    bg.set(1, 0, {0, 0, 1, 1});
    comp::write(fg, (work / "fg.exr").string());
    comp::write(bg, (work / "bg.exr").string());
    const std::string ld = "cd " + quote(work.string()) + " && LD_LIBRARY_PATH=" + quote((prefix / libdir).string()) + " ";
    ASSERT_EQ(run(ld + quote((work / "over").string()) + " fg.exr bg.exr over.exr", work / "over.log"), 0)
        << slurp(work / "over.log");
    ASSERT_EQ(run(ld + quote((work / "script").string()) + " 'A over B' script.exr A=fg.exr B=bg.exr", work / "script.log"), 0)
        << slurp(work / "script.log");
    const comp::Image o = comp::read((work / "over.exr").string());
    expect_pixel_near(o.at(0, 0), {0.5f, 0, 0.5f, 1}, 0, "red over blue");
    EXPECT_TRUE(comp::test::same_bits(comp::read((work / "script.exr").string()), o));
}
