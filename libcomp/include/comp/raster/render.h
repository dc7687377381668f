// comp::raster — the embedded rasterizer: scene files in, premultiplied layers out.
//
//     auto scene = comp::raster::load_scene("scenes/planet.json");
//     comp::Image planet = comp::raster::render(*scene, {.pass = comp::raster::Pass::Color,
//                                                        .objects = {"Planet"}});
//
// Linked as comp::raster (libcomp_raster), apart from the core comp library, so that only a
// program that renders loads the JSON and OBJ parsers.
//
// The pipeline follows OpenGL's fixed function (docs/scene-format.md has the details):
// MVP transform, homogeneous clipping, top-left fill rule, perspective-correct attributes,
// depth test LESS, the fixed-function lighting formula, shadow maps, supersampled coverage.
// Results are linear, premultiplied RGBA over transparent, ready for comp's operators.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "comp/deep.h"
#include "comp/image.h"
#include "comp/stream.h"

namespace comp::raster {

// What a render produces (see docs/scene-format.md, "Passes"):
//   Color  - the lit, textured, fogged picture, premultiplied.
//   Shadow - black with alpha = 1 - lit/unshadowed luminance (the chosen lights' shadows only),
//            so `shadow over plate` darkens an unshadowed plate to the shadowed picture.
//   Matte  - coverage × opacity of the chosen objects, as white premultiplied (c = a).
//   Depth  - the matte plus Z (eye-space distance along the view axis) in the depth channel.
//   Deep   - every fragment of the chosen objects, shaded as Color, as a deep image
//            (RenderPlan::draw_deep; draw() gives its flattening): docs/deep.md.
enum class Pass { Color, Shadow, Matte, Depth, Deep };

// "color", "shadow", "matte", "depth", "deep"; nullopt for anything else.
std::optional<Pass> find_pass(std::string_view name);
std::string_view pass_name(Pass pass);

// The most anti-aliasing samples per pixel, for a scene's "samples" and a request's alike
// (the script checker holds render(samples=...) to it too): each sample draws the whole
// scene once more, and 256 already resolve coverage to 1/256 (the grid is 1/256 pixel).
inline constexpr int max_samples = 256;

struct RenderRequest {
    Pass pass = Pass::Color;
    std::vector<std::string> objects;   // names of objects to draw; empty = all
    std::vector<std::string> lights;    // shadow pass: lights whose loss is measured; empty = all
    int samples = 0;                    // anti-aliasing samples per pixel (1..max_samples); 0 = the scene's own
    int threads = 0;                    // 0 = all
};

class Scene;  // parsed, validated scene (libcomp/raster/scene.h)

// Throws comp::Error "<path>: objects[2].material: unknown material 'rubyy' (did you mean 'ruby'?)".
std::shared_ptr<const Scene> load_scene(const std::string& path);
// The same from text; source_name is the prefix of messages, and relative file names
// (textures, meshes) are resolved against its directory.
std::shared_ptr<const Scene> parse_scene(const std::string& json_text, const std::string& source_name);

// The frame: [0,width)x[0,height).
comp::Box scene_display(const Scene& scene);

// The scene's "dither" (GL_DITHER): an 8-bit file written from its renders is dithered
// (comp::ReadReport::dither, comp::WriteOptions::dither); the images render() returns never are.
bool scene_dithers(const Scene& scene);

// The vertex stage of one request, done once: the chosen objects and lights, their clipped
// triangles, and so the data window. draw() runs the fragment stage. The scene must outlive
// the plan. Lets a script find out what a render covers before deciding to render, without
// transforming and clipping the scene a second time when it does.
class RenderPlan {
  public:
    RenderPlan(RenderPlan&&) noexcept;
    RenderPlan& operator=(RenderPlan&&) noexcept;
    ~RenderPlan();

    // The data window draw() covers: the bounding box of the pixels the chosen objects can
    // cover (not the whole frame); only those are shaded.
    const comp::Box& extent() const;
    // The frame, [0,width)x[0,height).
    comp::Box display() const;
    // Premultiplied linear RGBA over transparent (plus Z for Depth), on extent(). Each call
    // draws anew: the plan keeps only the vertex stage.
    comp::Image draw() const;
    // The Deep pass: per pixel one sample per layer of each chosen object (its k-th fragment
    // by depth in every anti-aliasing sample pass, averaged over the passes: coverage becomes
    // alpha, premultiplied colour shaded as the Color pass), at the layer's mean eye distance
    // (Z = ZBack). Opaque and transparent objects alike, none hiding another: merging the
    // deep renders of two sets of objects and flattening is the order-independent render of
    // both together. Throws Error for any other pass.
    comp::DeepImage draw_deep() const;
    // The same pixels as draw(), bit for bit, drawn a band of whole rows of extent() at a
    // time as comp::stream reads them (a render feeding a fused composite is never held
    // whole): read() draws the band's rows, with Z when the band has a depth channel (the
    // depth pass; the deep pass's flattening, whose samples are made and flattened band by
    // band). The shadow maps and drawing order are made on the first band with rows. The
    // plan must outlive the source.
    std::unique_ptr<comp::BandSource> bands() const;

  private:
    struct Impl;
    explicit RenderPlan(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;  // null only after a move
    friend RenderPlan plan(const Scene& scene, const RenderRequest& request);
};

// Throws comp::Error for unknown object or light names, or too many samples. The plan keeps
// a pointer to `scene`: keep the shared_ptr load_scene() returned for as long as the plan
// (`plan(*load_scene(p), r)` dangles once the statement ends).
RenderPlan plan(const Scene& scene, const RenderRequest& request);

// plan(scene, request).draw().
comp::Image render(const Scene& scene, const RenderRequest& request);

// Object names in scene order.
std::vector<std::string> object_names(const Scene& scene);
std::vector<std::string> light_names(const Scene& scene);

}  // namespace comp::raster
