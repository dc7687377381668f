// comp — the eager API for pipelines: one operator, whole images in, a new image out.
//
//     comp::Image a = comp::read("fg.exr"), b = comp::read("bg.exr");
//     comp::write(comp::over(a, b), "out.exr");
//
// Each call is a one-node Graph (graph.h) evaluated at once, computing only the result's
// extent. Operands may have different display windows: a binary operator's result has B's
// (`over(logo, plate)` is plate-sized) and holds the data the extent rule gives.
#pragma once

#include "comp/graph.h"
#include "comp/image.h"
#include "comp/ops.h"

namespace comp {

Image composite(BinaryOp op, const Image& a, const Image& b, const EvalOptions& options = {});
Image apply(UnaryOp op, const Image& a, float parameter, const EvalOptions& options = {});

inline Image clear(const Image& a, const Image& b) { return composite(BinaryOp::Clear, a, b); }
inline Image src(const Image& a, const Image& b) { return composite(BinaryOp::Src, a, b); }
inline Image dst(const Image& a, const Image& b) { return composite(BinaryOp::Dst, a, b); }
inline Image over(const Image& a, const Image& b) { return composite(BinaryOp::Over, a, b); }
inline Image dst_over(const Image& a, const Image& b) { return composite(BinaryOp::DstOver, a, b); }
inline Image under(const Image& a, const Image& b) { return composite(BinaryOp::DstOver, a, b); }
inline Image in(const Image& a, const Image& b) { return composite(BinaryOp::In, a, b); }
inline Image dst_in(const Image& a, const Image& b) { return composite(BinaryOp::DstIn, a, b); }
inline Image out(const Image& a, const Image& b) { return composite(BinaryOp::Out, a, b); }
inline Image held_out_by(const Image& a, const Image& b) { return composite(BinaryOp::Out, a, b); }
inline Image dst_out(const Image& a, const Image& b) { return composite(BinaryOp::DstOut, a, b); }
inline Image atop(const Image& a, const Image& b) { return composite(BinaryOp::Atop, a, b); }
inline Image dst_atop(const Image& a, const Image& b) { return composite(BinaryOp::DstAtop, a, b); }
inline Image xor_(const Image& a, const Image& b) { return composite(BinaryOp::Xor, a, b); }
inline Image plus(const Image& a, const Image& b) { return composite(BinaryOp::Plus, a, b); }

// darken(A, phi) = (phi*c, a); dissolve(A, sigma) = (sigma*c, sigma*a); opaque(A, w) = (c, w*a).
inline Image darken(const Image& a, float phi) { return apply(UnaryOp::Darken, a, phi); }
inline Image dissolve(const Image& a, float sigma) { return apply(UnaryOp::Dissolve, a, sigma); }
inline Image opaque(const Image& a, float omega) { return apply(UnaryOp::Opaque, a, omega); }

// Placement and framing (Graph::translate, crop, reframe, resample): translate moves the data
// by whole pixels and keeps the frame; crop keeps the pixels inside `box` and the frame;
// reframe sets the frame and moves no pixel; resize scales the frame onto [0,w)x[0,h).
Image translate(const Image& a, int dx, int dy, const EvalOptions& options = {});
Image crop(const Image& a, const Box& box, const EvalOptions& options = {});
Image reframe(const Image& a, const Box& frame, const EvalOptions& options = {});
Image resize(const Image& a, int width, int height, ResampleFilter filter = ResampleFilter::Lanczos3,
             const EvalOptions& options = {});

}  // namespace comp
