// comp — reading and writing through OpenImageIO: everything but the fast EXR path.
//
// Built as its own module (libcomp_oiio.so) and loaded by libcomp the first time a file
// needs it (oiio_module.h), because Debian's OpenImageIO brings some 250 libraries that
// cost about a second and 120 MB to load; EXR-only work never loads them. The alpha and
// colour policy it applies is libcomp's (io_policy.h), and it writes what an output plan
// (output_plan.h) decided, so both paths treat a file the same way.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "atomic_file.h"
#include "color.h"
#include "comp/error.h"
#include "comp/io.h"
#include "exr_io.h"
#include "exr_layers.h"
#include "io_policy.h"
#include "oiio_module.h"
#include "output_plan.h"

namespace comp::detail {
namespace {

// Which file channel feeds each of R, G, B, A, Z (-1: none).
struct ChannelMap {
    int r = -1, g = -1, b = -1, a = -1, z = -1;
};

ChannelMap map_channels(const std::string& path, const OIIO::ImageSpec& spec, const std::string& layer) {
    // The first channel of each role in the layer (exr_layers.h), as the fast EXR path picks them.
    exr::require_layer(path, spec.channelnames, layer);
    const exr::RoleIndex first = exr::find_roles(spec.channelnames, layer);
    ChannelMap m;
    m.a = first[exr::Role::A];
    if (m.a < 0 && layer.empty() && spec.alpha_channel >= 0 && spec.alpha_channel < spec.nchannels) m.a = spec.alpha_channel;
    m.z = first[exr::Role::Z];
    if (m.z < 0 && layer.empty() && spec.z_channel >= 0 && spec.z_channel < spec.nchannels) m.z = spec.z_channel;
    int r = first[exr::Role::R], g = first[exr::Role::G], b = first[exr::Role::B], y = first[exr::Role::Y];
    if (r >= 0 && g >= 0 && b >= 0) {
        m.r = r, m.g = g, m.b = b;
        return m;
    }
    if (y >= 0) {
        m.r = m.g = m.b = y;
        return m;
    }
    // Unnamed channels of a common layout go by position: grey, grey+alpha, RGB, RGBA.
    int colour = spec.nchannels - (m.a >= 0) - (m.z >= 0);
    if (spec.nchannels <= 4 && (colour == 1 || colour == 3)) {
        std::vector<int> rest;
        for (int i = 0; i < spec.nchannels; ++i)
            if (i != m.a && i != m.z) rest.push_back(i);
        if (colour == 1) m.r = m.g = m.b = rest[0];
        else m.r = rest[0], m.g = rest[1], m.b = rest[2];
        return m;
    }
    if (spec.nchannels == 2 && m.a < 0 && m.z < 0) {  // grey + alpha with unusual names
        m.r = m.g = m.b = 0;
        m.a = 1;
        return m;
    }
    if (spec.nchannels == 4 && m.a < 0 && m.z < 0) {  // RGBA with unusual names
        m.r = 0, m.g = 1, m.b = 2, m.a = 3;
        return m;
    }
    std::string found;
    for (int i = 0; i < spec.nchannels; ++i) found += (i ? ", " : "") + spec.channelnames[i];
    throw IoError(path, "cannot tell colour channels apart: need R,G,B or Y (with optional A/alpha, Z); "
                        "the file has " + std::to_string(spec.nchannels) + " channels: " + found);
}

bool is_float_type(OIIO::TypeDesc t) {
    return t.basetype == OIIO::TypeDesc::HALF || t.basetype == OIIO::TypeDesc::FLOAT ||
           t.basetype == OIIO::TypeDesc::DOUBLE;
}

// The widest of the channels' types as an output data type (ReadReport::data_type):
// integers wider than 16 bits, and doubles, count as float.
std::string data_type_of(const OIIO::ImageSpec& spec, const ChannelMap& m) {
    int widest = 0;  // 0 uint8, 1 uint16, 2 half, 3 float
    for (int c : {m.r, m.g, m.b, m.a}) {
        if (c < 0) continue;
        const OIIO::TypeDesc t = spec.channelformat(c);
        const int w = t.basetype == OIIO::TypeDesc::UINT8 || t.basetype == OIIO::TypeDesc::INT8     ? 0
                      : t.basetype == OIIO::TypeDesc::UINT16 || t.basetype == OIIO::TypeDesc::INT16 ? 1
                      : t.basetype == OIIO::TypeDesc::HALF                                          ? 2
                                                                                                    : 3;
        widest = std::max(widest, w);
    }
    static const char* const names[] = {"uint8", "uint16", "half", "float"};
    return names[widest];
}

// Moves `in` to the part (subimage) `options` names, by the rule of exr_layers.h. Only
// EXR parts are chosen among without a choice: a multi-page TIFF reads its first page.
void seek_part(const std::string& path, OIIO::ImageInput& in, const ReadOptions& options, ReadReport& report) {
    const bool exr_file = std::strcmp(in.format_name(), "openexr") == 0;
    if (options.part.empty() && !exr_file) return;
    std::vector<exr::PartInfo> parts;
    for (int i = 0; in.seek_subimage(i, 0); ++i)
        parts.push_back({in.spec().get_string_attribute("name"), in.spec().channelnames});
    const int part = exr::choose_part(path, parts, options.part, report.part);
    if (!in.seek_subimage(part, 0)) throw IoError(path, "cannot read part " + std::to_string(part) + ": " + in.geterror());
}

Image read_oiio(const std::string& path, const ReadOptions& options, ReadReport& report) {
    // Ask for the file's values as stored: OpenImageIO would otherwise premultiply
    // unassociated alpha itself, before (and so without) linearizing.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) throw IoError(path, "cannot read: " + OIIO::geterror());
    seek_part(path, *in, options, report);
    report.part_index = in->current_subimage();
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.deep) throw IoError(path, "deep images are not supported (comp images are flat)");
    if (spec.depth > 1) throw IoError(path, "volume images are not supported");
    if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1) throw IoError(path, "image has no pixels");
    report.channels.assign(spec.channelnames.begin(), spec.channelnames.end());
    ChannelMap m = map_channels(path, spec, options.layer);
    report.had_alpha = m.a >= 0;
    report.colour_channels = m.r == m.g && m.g == m.b ? 1 : 3;
    report.data_type = data_type_of(spec, m);
    report.unassociated = m.a >= 0 && spec.get_int_attribute("oiio:UnassociatedAlpha", 0) != 0;
    report.colorspace = colorspace_for(path, options.colorspace, is_float_type(spec.format));

    const int n = spec.nchannels;
    Box data{spec.x, spec.y, spec.x + spec.width, spec.y + spec.height};
    Box display = spec.full_width > 0 && spec.full_height > 0
                      ? Box{spec.full_x, spec.full_y, spec.full_x + spec.full_width, spec.full_y + spec.full_height}
                      : data;
    Image img(display, data, Init::Uninitialized, m.z >= 0);
    const std::size_t count = img.pixel_count();
    if (n <= 4 && m.z < 0) {
        // Up to four channels are read straight into the image (channel k at float k of
        // each pixel) and then put in their places, with no second buffer to fill.
        if (!in->read_image(in->current_subimage(), 0, 0, n, OIIO::TypeDesc::FLOAT, img.pixels(), 4 * sizeof(float),
                            OIIO::stride_t(4 * sizeof(float)) * data.width()))
            throw IoError(path, "cannot read pixels: " + in->geterror());
        for_pixels(count, [&](std::size_t begin, std::size_t end) {
            float* p = img.pixels() + begin * 4;
            for (std::size_t i = begin; i < end; ++i, p += 4) {
                const float v[4] = {p[0], n > 1 ? p[1] : 0.f, n > 2 ? p[2] : 0.f, n > 3 ? p[3] : 0.f};
                p[0] = v[m.r];
                p[1] = v[m.g];
                p[2] = v[m.b];
                p[3] = m.a >= 0 ? v[m.a] : 1.f;
            }
        });
    } else {
        // Not zero-filled: read_image writes every value.
        std::unique_ptr<float[]> buf(new float[count * std::size_t(n)]);
        if (!in->read_image(in->current_subimage(), 0, 0, n, OIIO::TypeDesc::FLOAT, buf.get()))
            throw IoError(path, "cannot read pixels: " + in->geterror());
        for_pixels(count, [&](std::size_t begin, std::size_t end) {
            float* out = img.pixels() + begin * 4;
            const float* src = buf.get() + begin * n;
            for (std::size_t i = begin; i < end; ++i, out += 4, src += n) {
                out[0] = src[m.r];
                out[1] = src[m.g];
                out[2] = src[m.b];
                out[3] = m.a >= 0 ? src[m.a] : 1.f;
            }
        });
        if (m.z >= 0)
            for (int y = data.y0; y < data.y1; ++y) {
                float* zr = img.depth_row(y);
                const float* src = buf.get() + std::size_t(y - data.y0) * data.width() * n;
                for (int x = 0; x < data.width(); ++x) zr[x] = src[std::size_t(x) * n + m.z];
            }
    }
    in->close();
    report.nonfinite = count_nonfinite(img);

    if (report.unassociated) {
        // Decode, linearize, premultiply: in that order, in float.
        color::convert(img.pixels(), count, report.colorspace, working_space());
        premultiply(img.pixels(), count);
    } else {
        convert_associated(img.pixels(), count, report.colorspace, working_space());
    }
    return img;
}

std::unique_ptr<OIIO::ImageOutput> create_output(const std::string& path, const std::string& ext) {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
        OIIO::geterror();  // clear OpenImageIO's pending message
        throw OptionError(path, "unknown image format for extension '." + ext + "'");
    }
    return out;
}

int writer_channels(const std::string& path, const std::string& ext) {
    return create_output(path, ext)->supports("alpha") ? 4 : 3;
}

// OpenImageIO's output goes through this proxy into the AtomicFile, which checks every write
// (atomic_file.h). A failed write is reported to the format as done: libjpeg ends the
// process on a failed write, and the others carry on or ignore it; the AtomicFile remembers
// the failure, and commit() refuses the file. Reads are for libraries that reread what they
// wrote.
class AtomicProxy : public OIIO::Filesystem::IOProxy {
  public:
    explicit AtomicProxy(AtomicFile& file) : IOProxy(file.target(), Write), file_(file) {}
    const char* proxytype() const override { return "comp-atomic-file"; }
    int64_t tell() override { return int64_t(file_.tell()); }
    bool seek(int64_t offset) override {
        file_.seek(std::uint64_t(offset));
        m_pos = offset;
        return true;
    }
    size_t write(const void* buf, size_t size) override {
        file_.write(buf, size);
        m_pos = int64_t(file_.tell());
        return size;
    }
    size_t pwrite(const void* buf, size_t size, int64_t offset) override {
        const std::uint64_t here = file_.tell();
        file_.seek(std::uint64_t(offset));
        file_.write(buf, size);
        file_.seek(here);
        return size;
    }
    size_t read(void* buf, size_t size) override {
        const size_t got = file_.read(buf, size);
        m_pos = int64_t(file_.tell());
        return got;
    }
    size_t pread(void* buf, size_t size, int64_t offset) override {
        const std::uint64_t here = file_.tell();
        file_.seek(std::uint64_t(offset));
        const size_t got = file_.read(buf, size);
        file_.seek(here);
        return got;
    }
    size_t size() const override { return size_t(file_.size()); }

  private:
    AtomicFile& file_;
};

// Only formats whose writer produces through a proxy exactly the bytes it writes to a named
// file use it (checked byte for byte with OpenImageIO 2.4). TIFF is not one: its writer
// cannot read back through a proxy the directories libtiff rereads, and the file comes out
// broken. The other formats write the temporary by name, and check_reads_back() stands in
// for the write checks the proxy would have made.
bool writes_through_proxy(OIIO::ImageOutput& out) {
    static const char* const verified[] = {"png", "jpeg",     "bmp", "targa", "hdr",
                                           "pnm", "webp",     "gif", "iff",   "jpeg2000"};
    if (!out.supports("ioproxy")) return false;
    for (const char* name : verified)
        if (std::strcmp(out.format_name(), name) == 0) return true;
    return false;
}

// What the file says about itself: its size, data and display windows, type, alpha, colour
// space, compression. `box` is the region stored, `frame` the display window stored.
OIIO::ImageSpec output_spec(const OutputPlan& plan, const Box& box, const Box& frame) {
    OIIO::TypeDesc format = plan.type == DataType::UInt8    ? OIIO::TypeDesc::UINT8
                            : plan.type == DataType::UInt16 ? OIIO::TypeDesc::UINT16
                            : plan.type == DataType::Half   ? OIIO::TypeDesc::HALF
                                                            : OIIO::TypeDesc::FLOAT;
    const int stored = plan.grey ? plan.channels - 2 : plan.channels;
    OIIO::ImageSpec spec(box.width(), box.height(), stored, format);
    if (plan.grey) {
        spec.channelnames = stored == 2 ? std::vector<std::string>{"Y", "A"} : std::vector<std::string>{"Y"};
        spec.alpha_channel = stored == 2 ? 1 : -1;
    }
    spec.x = box.x0;
    spec.y = box.y0;
    spec.full_x = frame.x0;
    spec.full_y = frame.y0;
    spec.full_width = frame.width();
    spec.full_height = frame.height();
    if (plan.channels == 4 && !plan.associated) spec.attribute("oiio:UnassociatedAlpha", 1);
    spec.attribute("oiio:ColorSpace", plan.colorspace);
    if (!plan.compression.empty()) spec.attribute("compression", plan.compression);
    if (plan.ext == "jpg" || plan.ext == "jpeg") spec.attribute("CompressionQuality", plan.quality);
    return spec;
}

// A format written by name (TIFF and the rarer ones) checks its writes as its library does:
// libtiff ignores a failed write of its last directory, so on a full disk the close succeeds
// and the file is truncated. Decoding the whole temporary before it replaces the target is
// the check that cannot miss; these formats are off the hot path (PNG, JPEG and EXR are not
// written by name), so the cost of one decode is paid only where it buys safety.
void check_reads_back(const std::string& path, const std::string& temporary, const OIIO::ImageSpec& wrote) {
    auto in = OIIO::ImageInput::open(temporary);
    if (!in) {
        OIIO::geterror();
        throw IoError(path, "the file written does not read back (is the disk full?)");
    }
    const OIIO::ImageSpec& spec = in->spec();
    std::unique_ptr<float[]> values(new float[std::size_t(spec.width) * spec.height * spec.nchannels * std::max(spec.depth, 1)]);
    const bool same = spec.width == wrote.width && spec.height == wrote.height && spec.nchannels == wrote.nchannels;
    if (!same || !in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, values.get()))
        // (Not OpenImageIO's message: it names the temporary, which the user never sees.)
        throw IoError(path, "the file written does not read back whole (is the disk full?)");
}

// Keeps R (and A) of each pixel: what a grey file stores of a grey image.
void pack_grey(float* values, std::size_t pixels, int channels) {
    for (std::size_t i = 0; i < pixels; ++i) {
        const float* p = values + i * std::size_t(channels);
        float* out = values + i * std::size_t(channels - 2);
        const float r = p[0], a = channels == 4 ? p[3] : 0.f;
        out[0] = r;
        if (channels == 4) out[1] = a;
    }
}

void write_oiio(const Image& image, const OutputPlan& plan, AtomicFile& file, WriteReport& report) {
    const std::string& path = plan.path;
    const DataType type = plan.type;
    AtomicProxy proxy(file);  // declared before out, which may still write as it is destroyed
    std::unique_ptr<OIIO::ImageOutput> out = create_output(path, plan.ext);
    // Formats that can place a data window in a frame get both; the others store the frame.
    const bool windows = out->supports("displaywindow") && out->supports("origin") && !image.empty();
    Box box = windows ? image.data() : image.display();
    if (box.empty()) box = image.data().empty() ? Box{0, 0, 1, 1} : image.data();
    const OIIO::ImageSpec spec = output_spec(plan, box, windows ? image.display() : box);

    std::unique_ptr<float[]> values = prepare(image, box, plan.channels, plan.associated, plan.colorspace);
    if (plan.grey) pack_grey(values.get(), std::size_t(box.area()), plan.channels);
    const std::size_t n = std::size_t(box.area()) * std::size_t(spec.nchannels);
    report.channels = spec.nchannels;
    if (!is_float(type)) report.clamped = count_clamped(values.get(), n);
    if (type == DataType::Half) report.half_overflow = count_half_overflow(values.get(), n);
    // With or without the proxy the name given is the temporary's, so nothing ever writes
    // the target directly.
    const bool through_proxy = writes_through_proxy(*out);
    if (through_proxy) out->set_ioproxy(&proxy);
    if (!out->open(file.temporary(), spec)) throw IoError(path, "cannot write: " + out->geterror());
    bool ok;
    if (type == DataType::UInt8) {
        auto q = quantize_all<std::uint8_t>(values.get(), n, 255.0);
        ok = out->write_image(OIIO::TypeDesc::UINT8, q.get());
    } else if (type == DataType::UInt16) {
        auto q = quantize_all<std::uint16_t>(values.get(), n, 65535.0);
        ok = out->write_image(OIIO::TypeDesc::UINT16, q.get());
    } else {
        ok = out->write_image(OIIO::TypeDesc::FLOAT, values.get());
    }
    if (!ok) throw IoError(path, "cannot write pixels: " + out->geterror());
    if (!out->close()) throw IoError(path, "cannot finish writing: " + out->geterror());
    if (!through_proxy) check_reads_back(path, file.temporary(), spec);
}

const OiioPlugin plugin{&read_oiio, &writer_channels, &write_oiio};

}  // namespace
}  // namespace comp::detail

extern "C" const comp::detail::OiioPlugin* comp_oiio_plugin() { return &comp::detail::plugin; }
