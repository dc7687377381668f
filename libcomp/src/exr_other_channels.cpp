// comp — an EXR input's other channels, found and copied (exr_other_channels.h).
#include "exr_other_channels.h"

#include <ImfChannelList.h>
#include <ImfInputPart.h>
#include <ImfMultiPartInputFile.h>
#include <ImfPartType.h>

#include <cstring>

#include <sys/stat.h>

#include "comp/error.h"
#include "comp/limits.h"
#include "exr_layers.h"

namespace comp::exr {
namespace {

// The file's size and modification time, so that a changed input is noticed.
bool file_identity(const std::string& path, std::int64_t& size, std::int64_t& mtime) {
    struct stat st{};
    if (stat(path.c_str(), &st) != 0) return false;
    size = std::int64_t(st.st_size);
    mtime = std::int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
    return true;
}

bool is_own_channel(const std::string& name, const std::string& layer) {
    if (layer_channel_role(name, layer) != Role::None) return true;
    const Role main = layer_channel_role(name, "");
    return main != Role::None;  // R, G, B, A, Y, Z of the main layer: the output writes its own
}

std::size_t type_size(Imf::PixelType t) { return t == Imf::HALF ? 2 : 4; }

// OpenEXR addresses a slice as base + x * xStride + y * yStride for absolute (x, y): the
// base is the buffer moved back by the origin of what it holds (integer arithmetic, since
// the moved pointer may lie outside the buffer).
char* slice_base(void* first, const Box& box, std::size_t xs) {
    std::intptr_t p = reinterpret_cast<std::intptr_t>(first) - std::intptr_t(box.x0) * std::intptr_t(xs) -
                      std::intptr_t(box.y0) * std::intptr_t(xs * std::size_t(box.width()));
    return reinterpret_cast<char*>(p);
}

}  // namespace

OtherChannels find_other_channels(const std::string& path, int part, const std::string& layer) {
    OtherChannels c;
    try {
        Imf::MultiPartInputFile file(path.c_str(), 1);
        const Imf::Header& h = file.header(part);
        if (h.hasType() && (h.type() == Imf::DEEPSCANLINE || h.type() == Imf::DEEPTILE)) return c;
        for (auto it = h.channels().begin(); it != h.channels().end(); ++it)
            if (!is_own_channel(it.name(), layer) && it.channel().xSampling == 1 && it.channel().ySampling == 1)
                c.names.emplace_back(it.name());
        const Imath::Box2i& dw = h.dataWindow();
        c.data = Box{dw.min.x, dw.min.y, dw.max.x + 1, dw.max.y + 1};
    } catch (const std::exception&) {
        return OtherChannels{};  // the pixel path reads the same header and says what is wrong with it
    }
    if (c.names.empty() || !file_identity(path, c.file_size, c.file_mtime)) return OtherChannels{};
    c.path = path;
    c.part = part;
    c.present = c.data;
    return c;
}

struct OtherChannelRows::State {
    OtherChannels channels;
    std::string target;
    std::unique_ptr<Imf::MultiPartInputFile> file;
    std::unique_ptr<Imf::InputPart> part;
    std::vector<Imf::PixelType> types;        // parallel to channels.names
    std::vector<std::vector<char>> out, in;   // per channel: the output's rows, the file's rows
};

OtherChannelRows::OtherChannelRows(const OtherChannels& channels, const std::string& target)
    : s_(std::make_unique<State>()) {
    State& s = *s_;
    s.channels = channels;
    s.target = target;
    std::int64_t size = 0, mtime = 0;
    const std::string what = "the other channels of " + channels.path;
    if (!file_identity(channels.path, size, mtime))
        throw IoError(target, "cannot copy " + what + ": the file is gone");
    if (size != channels.file_size || mtime != channels.file_mtime)
        throw IoError(target, "cannot copy " + what + ": the file has changed since it was read");
    try {
        s.file = std::make_unique<Imf::MultiPartInputFile>(channels.path.c_str(), 1);
        s.part = std::make_unique<Imf::InputPart>(*s.file, channels.part);
        for (const std::string& n : channels.names) {
            const Imf::Channel* ch = s.part->header().channels().findChannel(n);
            if (!ch) throw IoError(target, "cannot copy " + what + ": it has no channel '" + n + "'");
            s.types.push_back(ch->type);
        }
    } catch (const IoError&) {
        throw;
    } catch (const std::exception& e) {
        throw IoError(target, "cannot copy " + what + ": " + e.what());
    }
    s.out.resize(channels.names.size());
    s.in.resize(channels.names.size());
}

OtherChannelRows::~OtherChannelRows() = default;

void OtherChannelRows::add_to(Imf::Header& header) const {
    for (std::size_t i = 0; i < s_->channels.names.size(); ++i)
        header.channels().insert(s_->channels.names[i], Imf::Channel(s_->types[i]));
}

void OtherChannelRows::insert(Imf::FrameBuffer& fb, const Box& rows) {
    State& s = *s_;
    const OtherChannels& c = s.channels;
    // The output pixels that hold the file's values, and the file's rows they come from.
    const Box moved{c.data.x0 + c.dx, c.data.y0 + c.dy, c.data.x1 + c.dx, c.data.y1 + c.dy};
    const Box copy = intersect(intersect(c.present, moved), rows);
    const Box file_rows{c.data.x0, copy.y0 - c.dy, c.data.x1, copy.y1 - c.dy};
    std::size_t bytes = 0;
    for (Imf::PixelType t : s.types)
        bytes += checked_mul(std::size_t(rows.area()) + std::size_t(file_rows.area()), type_size(t),
                             "the rows of the other channels");
    reserve_memory(bytes, std::to_string(c.names.size()) + " other channels of " + c.path + ", " +
                              std::to_string(rows.height()) + " rows at a time");
    Imf::FrameBuffer from;
    for (std::size_t i = 0; i < c.names.size(); ++i) {
        const std::size_t ts = type_size(s.types[i]);
        s.out[i].assign(checked_mul(std::size_t(rows.area()), ts, "the rows of the other channels"), 0);
        fb.insert(c.names[i], Imf::Slice(s.types[i], slice_base(s.out[i].data(), rows, ts), ts, ts * rows.width()));
        if (copy.empty()) continue;
        s.in[i].resize(checked_mul(std::size_t(file_rows.area()), ts, "the rows of the other channels"));
        from.insert(c.names[i], Imf::Slice(s.types[i], slice_base(s.in[i].data(), file_rows, ts), ts,
                                           ts * file_rows.width()));
    }
    if (copy.empty()) return;
    try {
        s.part->setFrameBuffer(from);
        s.part->readPixels(file_rows.y0, file_rows.y1 - 1);
    } catch (const std::exception& e) {
        throw IoError(s.target, "cannot copy the other channels of " + c.path + ": " + e.what());
    }
    for (std::size_t i = 0; i < c.names.size(); ++i) {
        const std::size_t ts = type_size(s.types[i]);
        for (int y = copy.y0; y < copy.y1; ++y)
            std::memcpy(s.out[i].data() + (std::size_t(y - rows.y0) * rows.width() + (copy.x0 - rows.x0)) * ts,
                        s.in[i].data() + (std::size_t(y - c.dy - file_rows.y0) * file_rows.width() +
                                          (copy.x0 - c.dx - file_rows.x0)) * ts,
                        std::size_t(copy.width()) * ts);
    }
}

}  // namespace comp::exr
