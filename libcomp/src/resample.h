// comp (internal) — scaling an image to a new frame with a separable filter (resample.cpp),
// for Graph::resample. Both functions map the source frame onto the destination frame
// [0,width)x[0,height), pixel centres to pixel centres, as OpenImageIO's resize does.
#pragma once

#include "comp/graph.h"
#include "comp/image.h"

namespace comp::detail {

// Where the scaled value of a source whose data lies in `extent` can be non-zero: the box of
// destination pixels that `extent`, scaled, overlaps. Throws comp::Error
// when that box would leave the 32-bit range of a Box.
Box resample_extent(const Box& extent, const Box& frame, int width, int height, ResampleFilter filter);

// src (premultiplied; zero outside its data window) scaled from src.display() onto
// [0,width)x[0,height), computed over resample_extent(src.data(), ...): a horizontal pass into
// a buffer of the source's rows, then a vertical pass. Each pixel's weights are normalized
// over the taps inside src.data().
Image resample_image(const Image& src, int width, int height, ResampleFilter filter);

}  // namespace comp::detail
