// comp::raster — OpenGL's per-fragment operations, as per-object state: the scissor test,
// the alpha test, the stencil test and its operations, the depth test with its function
// and write mask, and blending with any of GL's factors (separately for colour and alpha),
// a constant colour and the five equations. Their order is OpenGL's:
//
//     scissor -> alpha test -> stencil test -> depth test -> blending
//
// An object that sets none of it has no FragmentState and is drawn as before (the
// visibility buffer and premultiplied over); a scene in which some object sets it is drawn
// in file order, fragment by fragment, as a GL program draws it (render.cpp).
//
// The source colour the blend factors see is the fragment colour a GL program outputs:
// straight (c, a) for ordinary objects, as glColor4f gives it, so that
// glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA) reads as in the course notes; already
// multiplied for `premultiplied` objects. The destination is the colour buffer.
#pragma once

#include <cstdint>

#include "comp/image.h"
#include "raster/math.h"

namespace comp::raster {

// glAlphaFunc, glDepthFunc and glStencilFunc's comparisons: fragment value `op` reference.
enum class CompareFunc { Never, Less, Equal, Lequal, Greater, Notequal, Gequal, Always };
enum class StencilOp { Keep, Zero, Replace, Incr, IncrWrap, Decr, DecrWrap, Invert };
enum class BlendFactor {
    Zero, One, SrcColor, OneMinusSrcColor, DstColor, OneMinusDstColor, SrcAlpha, OneMinusSrcAlpha,
    DstAlpha, OneMinusDstAlpha, ConstantColor, OneMinusConstantColor, ConstantAlpha, OneMinusConstantAlpha,
    SrcAlphaSaturate
};
enum class BlendEquation { Add, Subtract, ReverseSubtract, Min, Max };

bool compare(CompareFunc f, float value, float reference);

struct StencilState {
    CompareFunc func = CompareFunc::Always;  // (ref & mask) func (stencil & mask)
    int ref = 0;
    std::uint8_t mask = 0xff, write_mask = 0xff;
    StencilOp fail = StencilOp::Keep, zfail = StencilOp::Keep, zpass = StencilOp::Keep;
};

struct BlendState {
    BlendFactor src_rgb = BlendFactor::One, dst_rgb = BlendFactor::Zero;
    BlendFactor src_alpha = BlendFactor::One, dst_alpha = BlendFactor::Zero;
    BlendEquation eq_rgb = BlendEquation::Add, eq_alpha = BlendEquation::Add;
    Vec4 color{0, 0, 0, 0};  // glBlendColor
};

// One object's per-fragment state; the defaults are OpenGL's.
struct FragmentState {
    bool scissor = false;
    Box scissor_box;  // raster pixels (row 0 at the top); the scene gives GL's glScissor(x, y, w, h)
    CompareFunc alpha_func = CompareFunc::Always;
    float alpha_ref = 0.f;
    bool stencil_test = false;
    StencilState stencil;
    bool depth_test = true;
    CompareFunc depth_func = CompareFunc::Less;
    bool depth_write = true;
    bool blend = false;        // off: the fragment replaces the colour buffer
    BlendState blending;
    bool straight_source = true;  // the blend source is the straight colour (false: premultiplied object)
};

// The stencil and depth tests of one fragment at window depth z, updating the buffers as
// GL does (stencil ops by outcome, depth written on a pass when the mask allows). True when
// the fragment goes on to blending.
bool stencil_and_depth(const FragmentState& s, float z, float& depth, std::uint8_t& stencil);

// GL's blending of source fragment src onto destination dst (both RGBA).
Pixel blend(const BlendState& b, const Pixel& src, const Pixel& dst);

}  // namespace comp::raster
