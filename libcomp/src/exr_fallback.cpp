// comp — OpenEXR's C++ reader behind the fast path (exr_fallback.h).
#include "exr_fallback.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputPart.h>
#include <ImfMultiPartInputFile.h>
#include <OpenEXRConfig.h>
#include <openexr.h>
#include <tbb/info.h>

#include <algorithm>
#include <cstdint>

#include "comp/error.h"

namespace comp::exr {

bool core_decodes(int compression, bool wide_channels) {
#if OPENEXR_VERSION_MAJOR == 3 && OPENEXR_VERSION_MINOR < 2
    // OpenEXRCore 3.1 has no DWA decoder, and misplaces the values of B44/B44A files with
    // 32-bit channels (which B44 stores uncompressed beside its half blocks): a float B44
    // file written by OpenEXR read back wrong by up to 0.5 on values in [0.5, 1].
    if (compression == EXR_COMPRESSION_DWAA || compression == EXR_COMPRESSION_DWAB) return false;
    if (wide_channels && (compression == EXR_COMPRESSION_B44 || compression == EXR_COMPRESSION_B44A)) return false;
#else
    (void)compression;
    (void)wide_channels;
#endif
    return true;
}

struct ImfRows::State {
    std::string path;
    std::unique_ptr<Imf::MultiPartInputFile> file;
    std::unique_ptr<Imf::InputPart> part;
    std::vector<std::pair<std::string, int>> slots;
};

ImfRows::ImfRows(const std::string& path, int part, const Box& data, std::vector<std::pair<std::string, int>> slots)
    : s_(std::make_unique<State>()) {
    s_->path = path;
    s_->slots = std::move(slots);
    try {
        s_->file = std::make_unique<Imf::MultiPartInputFile>(path.c_str(), std::max(1, tbb::info::default_concurrency()));
        s_->part = std::make_unique<Imf::InputPart>(*s_->file, part);
    } catch (const std::exception& e) {
        throw IoError(path, std::string("cannot read EXR: ") + e.what());
    }
    // The band buffers are sized from OpenEXRCore's reading of the header, and OpenEXR (not
    // built with the sanitizers) writes wherever its own reading of the header says. A hostile
    // header that the two read differently (a repeated dataWindow attribute, say) would have it
    // write outside the band, so the two must agree on every fact the slices rely on.
    const Imf::Header& header = s_->part->header();
    const Imath::Box2i& dw = header.dataWindow();
    const Box imf_data{dw.min.x, dw.min.y, int(std::int64_t(dw.max.x) + 1), int(std::int64_t(dw.max.y) + 1)};
    if (imf_data != data)
        throw IoError(path, "OpenEXR reads the data window of part " + std::to_string(part) + " as " + to_string(imf_data) +
                                " but OpenEXRCore as " + to_string(data) + "; the header is inconsistent");
    for (const auto& [name, slot] : s_->slots) {
        const Imf::Channel* channel = header.channels().findChannel(name);
        if (!channel || channel->xSampling != 1 || channel->ySampling != 1 ||
            (channel->type != Imf::HALF && channel->type != Imf::FLOAT))
            throw IoError(path, "OpenEXR and OpenEXRCore read channel '" + name + "' of part " + std::to_string(part) +
                                    " differently; the header is inconsistent");
    }
}

ImfRows::~ImfRows() = default;

void ImfRows::read_rows(Image& band) {
    const Box& b = band.data();
    if (b.empty()) return;
    // OpenEXR addresses a slice as base + x * xStride + y * yStride for absolute (x, y): the
    // base is the band's first pixel moved back by its origin (integer arithmetic, since the
    // moved pointer may lie outside the buffer).
    auto base = [&](const float* first, std::size_t xs, std::size_t ys) {
        return reinterpret_cast<char*>(reinterpret_cast<std::intptr_t>(first) - std::intptr_t(b.x0) * std::intptr_t(xs) -
                                       std::intptr_t(b.y0) * std::intptr_t(ys));
    };
    Imf::FrameBuffer fb;
    const std::size_t pxs = 4 * sizeof(float), pys = pxs * std::size_t(b.width());
    for (const auto& [name, slot] : s_->slots) {
        if (slot == 4) {
            if (!band.has_depth()) continue;
            fb.insert(name, Imf::Slice(Imf::FLOAT, base(band.depth_row(b.y0), sizeof(float), sizeof(float) * b.width()),
                                       sizeof(float), sizeof(float) * std::size_t(b.width())));
        } else {
            fb.insert(name, Imf::Slice(Imf::FLOAT, base(band.row(b.y0) + slot, pxs, pys), pxs, pys));
        }
    }
    try {
        s_->part->setFrameBuffer(fb);
        s_->part->readPixels(b.y0, b.y1 - 1);
    } catch (const std::exception& e) {
        throw IoError(s_->path, std::string("cannot decode EXR rows ") + std::to_string(b.y0) + " to " +
                                    std::to_string(b.y1 - 1) + ": " + e.what());
    }
}

}  // namespace comp::exr
