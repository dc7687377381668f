// comp — image files: the alpha and colour policy at the I/O edge.
//
// Inside comp a pixel is linear, premultiplied float. This file is the one place that
// converts to and from what files hold; docs/numerical-policy.md states the policy for
// users; the functions below implement it, one rule each where the rules differ.
//
// Reading:  values -> float -> (unassociated file: linearize, then premultiply)
//                             (associated file: as stored; only a non-linear colour space
//                              override costs an unpremultiply/convert/premultiply)
// Writing:  the reverse: (unassociated format: unpremultiply, encode, quantize)
//                        (associated float format: as held)
//                        (no alpha in the format: the colour over black, encoded)
#include "comp/io.h"

#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include "color.h"
#include "comp/error.h"
#include "comp/stream.h"
#include "exr_io.h"

namespace comp {
namespace fs = std::filesystem;

namespace {

// Runs body(begin, end) over [0, count) in parallel spans; for per-pixel passes.
template <class Body>
void for_pixels(std::size_t count, Body body) {
    constexpr std::size_t grain = 32768;
    if (count <= grain) {
        body(std::size_t(0), count);
        return;
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, grain),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); });
}

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

std::string extension_of(const std::string& path) {
    std::string ext = fs::path(path).extension().string();
    return lower(ext.empty() ? ext : ext.substr(1));
}

std::int64_t count_nonfinite(const Image& img) {
    const float* p = img.pixels();
    std::int64_t n = 0;
    for (std::size_t i = 0, e = img.pixel_count() * 4; i < e; ++i) n += !std::isfinite(p[i]);
    return n;
}

// The file's colour space: the caller's choice, else by the kind of values it stores.
std::string colorspace_for(const std::string& path, const std::string& requested, bool float_values) {
    try {
        return color::canonical(requested.empty() ? (float_values ? "scene_linear" : "sRGB") : requested);
    } catch (const Error& e) {
        throw IoError(path, e.what());
    }
}

// comp's working space is the config's scene_linear role ("linear" in the built-in
// config), so a $OCIO config with other names (ACES, ...) works too.
const std::string& working_space() {
    static const std::string role = "scene_linear";
    return role;
}

// Converts premultiplied pixels whose colour is in `from` to `to`. Colour conversions are
// defined on unassociated colour, so a non-identity conversion of associated pixels
// divides by alpha first and multiplies back after (alpha-0 colour is lost there).
void convert_associated(float* rgba, std::size_t count, const std::string& from, const std::string& to) {
    if (color::is_identity(from, to)) return;
    unpremultiply(rgba, count, false);
    color::convert(rgba, count, from, to);
    premultiply(rgba, count);
}

// ---------------------------------------------------------------- reading

// Which file channel feeds each of R, G, B, A, Z (-1: none).
struct ChannelMap {
    int r = -1, g = -1, b = -1, a = -1, z = -1;
};

ChannelMap map_channels(const std::string& path, const OIIO::ImageSpec& spec) {
    // The first channel of each role (exr::channel_role), as the fast EXR path picks them.
    int first[6] = {-1, -1, -1, -1, -1, -1};
    for (int i = 0; i < spec.nchannels; ++i) {
        exr::Role r = exr::channel_role(spec.channelnames[i]);
        if (r != exr::Role::None && first[int(r)] < 0) first[int(r)] = i;
    }
    ChannelMap m;
    m.a = first[int(exr::Role::A)];
    if (m.a < 0 && spec.alpha_channel >= 0 && spec.alpha_channel < spec.nchannels) m.a = spec.alpha_channel;
    m.z = first[int(exr::Role::Z)];
    if (m.z < 0 && spec.z_channel >= 0 && spec.z_channel < spec.nchannels) m.z = spec.z_channel;
    int r = first[int(exr::Role::R)], g = first[int(exr::Role::G)], b = first[int(exr::Role::B)],
        y = first[int(exr::Role::Y)];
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

Image read_oiio(const std::string& path, const ReadOptions& options, ReadReport& report) {
    // Ask for the file's values as stored: OpenImageIO would otherwise premultiply
    // unassociated alpha itself, before (and so without) linearizing.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) throw IoError(path, "cannot read: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.deep) throw IoError(path, "deep images are not supported (comp images are flat)");
    if (spec.depth > 1) throw IoError(path, "volume images are not supported");
    if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1) throw IoError(path, "image has no pixels");
    report.channels.assign(spec.channelnames.begin(), spec.channelnames.end());
    ChannelMap m = map_channels(path, spec);
    report.had_alpha = m.a >= 0;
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
        if (!in->read_image(0, 0, 0, n, OIIO::TypeDesc::FLOAT, img.pixels(), 4 * sizeof(float),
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
        if (!in->read_image(0, 0, 0, n, OIIO::TypeDesc::FLOAT, buf.get()))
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

// ---------------------------------------------------------------- writing

enum class DataType { UInt8, UInt16, Half, Float };

bool is_exr_extension(const std::string& ext) { return ext == "exr" || ext == "sxr" || ext == "mxr"; }

DataType parse_data_type(const std::string& path, const std::string& name, const std::string& ext) {
    if (name.empty()) return is_exr_extension(ext) ? DataType::Half : ext == "hdr" ? DataType::Float : DataType::UInt8;
    if (name == "uint8") return DataType::UInt8;
    if (name == "uint16") return DataType::UInt16;
    if (name == "half") return DataType::Half;
    if (name == "float") return DataType::Float;
    throw IoError(path, "unknown data type '" + name + "' (known: uint8, uint16, half, float)");
}

bool is_float(DataType t) { return t == DataType::Half || t == DataType::Float; }

// Round-to-nearest of the exact value v * max (computed in double, where it is exact),
// after clamping to the format's range [0, 1]; NaN stores as 0. The one place integer
// output is quantized, so 8-bit files are correctly rounded.
template <class T>
T quantize(float v, double max) {
    if (!(v > 0.f)) return T(0);  // also NaN
    if (v >= 1.f) return T(max);
    return T(std::floor(double(v) * max + 0.5));
}

// The process umask, read without changing it (umask() can only be read by setting it,
// which would race with other threads creating files).
mode_t current_umask() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("Umask:", 0) == 0) return mode_t(std::stoul(line.substr(6), nullptr, 8));
    return 022;
}

// A temporary file beside `target`, same extension so writers choose the same format.
// Created (so the name is ours) with the mode a new file would get under the umask.
std::string make_temp(const std::string& target) {
    fs::path t(target);
    fs::path dir = t.parent_path().empty() ? fs::path(".") : t.parent_path();
    std::string ext = t.extension().string();
    std::string leaf = ".";
    leaf.append(t.stem().string()).append(".tmp-XXXXXX").append(ext);
    std::string name = (dir / leaf).string();
    std::vector<char> tmpl(name.begin(), name.end());
    tmpl.push_back('\0');
    int fd = mkstemps(tmpl.data(), int(ext.size()));
    if (fd < 0) throw IoError(target, "cannot create a file in folder '" + dir.string() + "': " + std::strerror(errno));
    fchmod(fd, 0666 & ~current_umask());
    close(fd);
    return std::string(tmpl.data());
}

// The pixels to store, as float, in the format's channel layout, with the alpha and colour
// policy applied; `box` is the region written.
std::unique_ptr<float[]> prepare(const Image& image, const Box& box, int channels, bool associated,
                                 const std::string& colorspace) {
    // Buffers here are not zero-filled first: every value is written once.
    const std::size_t count = std::size_t(box.area());
    std::unique_ptr<float[]> rgba(new float[count * 4]);
    for (int y = box.y0; y < box.y1; ++y) {
        float* out = rgba.get() + std::size_t(y - box.y0) * box.width() * 4;
        Box inside = intersect(Box{box.x0, y, box.x1, y + 1}, image.data());
        if (inside.empty()) {
            std::fill(out, out + std::size_t(box.width()) * 4, 0.f);
            continue;
        }
        std::fill(out, out + std::size_t(inside.x0 - box.x0) * 4, 0.f);
        std::memcpy(out + std::size_t(inside.x0 - box.x0) * 4, image.pixel(inside.x0, y),
                    std::size_t(inside.width()) * 4 * sizeof(float));
        std::fill(out + std::size_t(inside.x1 - box.x0) * 4, out + std::size_t(box.width()) * 4, 0.f);
    }
    if (channels == 3) {
        // No alpha in the format: the premultiplied colour is the image over black.
        color::convert(rgba.get(), count, working_space(), colorspace);
        for (std::size_t i = 0; i < count; ++i)  // pack RGBA to RGB in place, front to back
            for (int c = 0; c < 3; ++c) rgba[i * 3 + c] = rgba[i * 4 + c];
        return rgba;
    }
    if (associated) {
        convert_associated(rgba.get(), count, working_space(), colorspace);
    } else {
        // Unassociated format (alpha stops at 1): unpremultiply, then encode.
        unpremultiply(rgba.get(), count, true);
        color::convert(rgba.get(), count, working_space(), colorspace);
    }
    return rgba;
}

template <class T>
std::unique_ptr<T[]> quantize_all(const float* v, std::size_t n, double max) {
    std::unique_ptr<T[]> q(new T[n]);
    for_pixels(n, [&](std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < e; ++i) q[i] = quantize<T>(v[i], max);
    });
    return q;
}

void write_oiio(const Image& image, const std::string& path, const std::string& tmp,
                std::unique_ptr<OIIO::ImageOutput> out, DataType type, const std::string& colorspace,
                const WriteOptions& options) {
    const std::string ext = extension_of(path);
    const int channels = out->supports("alpha") ? 4 : 3;
    const bool associated = is_float(type);  // float files hold associated alpha, integer files not
    // Formats that can place a data window in a frame get both; the others store the frame.
    const bool windows = out->supports("displaywindow") && out->supports("origin") && !image.empty();
    Box box = windows ? image.data() : image.display();
    if (box.empty()) box = image.data().empty() ? Box{0, 0, 1, 1} : image.data();

    OIIO::TypeDesc format = type == DataType::UInt8    ? OIIO::TypeDesc::UINT8
                            : type == DataType::UInt16 ? OIIO::TypeDesc::UINT16
                            : type == DataType::Half   ? OIIO::TypeDesc::HALF
                                                       : OIIO::TypeDesc::FLOAT;
    OIIO::ImageSpec spec(box.width(), box.height(), channels, format);
    spec.x = box.x0;
    spec.y = box.y0;
    const Box& frame = windows ? image.display() : box;
    spec.full_x = frame.x0;
    spec.full_y = frame.y0;
    spec.full_width = frame.width();
    spec.full_height = frame.height();
    if (channels == 4 && !associated) spec.attribute("oiio:UnassociatedAlpha", 1);
    spec.attribute("oiio:ColorSpace", colorspace);
    if (!options.compression.empty()) spec.attribute("compression", options.compression);
    if (ext == "jpg" || ext == "jpeg") spec.attribute("CompressionQuality", options.quality);

    std::unique_ptr<float[]> values = prepare(image, box, channels, associated, colorspace);
    const std::size_t n = std::size_t(box.area()) * channels;
    if (!out->open(tmp, spec)) throw IoError(path, "cannot write: " + out->geterror());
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
}

Image read_file(const std::string& path, const ReadOptions& options, ReadReport& report);

class ExrBandSource : public BandSource {
  public:
    explicit ExrBandSource(std::unique_ptr<exr::Reader> reader) : reader_(std::move(reader)) {}
    Box display() const override { return reader_->display(); }
    Box data() const override { return reader_->data(); }
    void read(Image& band) override { reader_->read_rows(band); }

  private:
    std::unique_ptr<exr::Reader> reader_;
};

class ExrBandSink : public BandSink {
  public:
    ExrBandSink(std::string path, const Box& display, const Box& data, exr::PixelType type,
                const std::string& compression)
        : path_(std::move(path)), tmp_(make_temp(path_)) {
        try {
            writer_ = std::make_unique<exr::Writer>(tmp_, display, data, type, compression, false);
        } catch (const std::exception& e) {
            std::remove(tmp_.c_str());
            throw IoError(path_, e.what());
        }
    }
    ~ExrBandSink() override {
        if (committed_) return;
        writer_.reset();
        std::remove(tmp_.c_str());
    }
    void write(const Image& band) override { writer_->write_rows(band); }
    void commit() override {
        writer_->finish();
        if (std::rename(tmp_.c_str(), path_.c_str()) != 0)
            throw IoError(path_, std::string("cannot replace the file: ") + std::strerror(errno));
        committed_ = true;
    }

  private:
    std::string path_, tmp_;
    std::unique_ptr<exr::Writer> writer_;
    bool committed_ = false;
};

}  // namespace

// ---------------------------------------------------------------- public

void unpremultiply(float* rgba, std::size_t count, bool alpha_above_one_as_one) {
    for_pixels(count, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
            float* p = rgba + i * 4;
            float a = p[3];
            if (alpha_above_one_as_one && a > 1.f) a = 1.f;
            if (!(a > 0.f)) {
                // Nothing to divide by: a transparent pixel's colour is stored as 0 (an
                // emissive alpha-0 pixel, c > 0 at a = 0, has no unassociated form).
                p[0] = p[1] = p[2] = 0.f;
                continue;
            }
            for (int c = 0; c < 3; ++c) p[c] = std::clamp(p[c] / a, -FLT_MAX, FLT_MAX);
        }
    });
}

void premultiply(float* rgba, std::size_t count) {
    for_pixels(count, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) {
            float* p = rgba + i * 4;
            p[0] *= p[3];
            p[1] *= p[3];
            p[2] *= p[3];
        }
    });
}

Image read(const std::string& path, const ReadOptions& options) {
    ReadReport report;
    return read(path, options, report);
}

Image read(const std::string& path, const ReadOptions& options, ReadReport& report) {
    try {
        return read_file(path, options, report);
    } catch (const std::bad_alloc&) {
        throw IoError(path, "not enough memory for an image of this size");
    }
}

namespace {

Image read_file(const std::string& path, const ReadOptions& options, ReadReport& report) {
    report = ReadReport{};
    std::error_code ec;
    if (!fs::exists(path, ec)) throw IoError(path, "no such file");
    if (fs::is_directory(path, ec)) throw IoError(path, "is a folder, not an image file");
    if (exr::is_exr(path)) {
        if (std::optional<Image> img = exr::read(path, report)) {
            // An EXR holds associated values: as they are, unless told they are not linear.
            report.colorspace = colorspace_for(path, options.colorspace, true);
            convert_associated(img->pixels(), img->pixel_count(), report.colorspace, working_space());
            return std::move(*img);
        }
    }
    return read_oiio(path, options, report);
}

}  // namespace

void write(const Image& image, const std::string& path, const WriteOptions& options) {
    const std::string ext = extension_of(path);
    if (ext.empty()) throw IoError(path, "no file extension to choose an image format by");
    fs::path parent = fs::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
        throw IoError(path, "folder '" + parent.string() + "' does not exist");
    DataType type = parse_data_type(path, options.data_type, ext);
    const bool is_exr = is_exr_extension(ext);
    std::unique_ptr<OIIO::ImageOutput> out;
    if (is_exr) {
        if (type != DataType::Half && type != DataType::Float)
            throw IoError(path, "EXR stores half or float, not '" + options.data_type + "'");
        try {
            exr::check_compression(options.compression);
        } catch (const Error& e) {
            throw IoError(path, e.what());
        }
    } else {
        out = OIIO::ImageOutput::create(path);
        if (!out) {
            OIIO::geterror();  // clear OpenImageIO's pending message
            throw IoError(path, "unknown image format for extension '." + ext + "'");
        }
        if ((ext == "png" || ext == "jpg" || ext == "jpeg") && is_float(type))
            throw IoError(path, "." + ext + " files store integers; use data type uint8 or uint16");
    }
    const std::string colorspace = colorspace_for(path, options.colorspace, is_float(type));

    // Nothing lost: everything goes to a temporary that replaces the target only on success.
    const std::string tmp = make_temp(path);
    try {
        if (is_exr) {
            if (color::is_identity(working_space(), colorspace)) {
                exr::write(image, tmp, type == DataType::Half ? exr::PixelType::Half : exr::PixelType::Float,
                           options.compression);
            } else {
                Image converted = image;
                convert_associated(converted.pixels(), converted.pixel_count(), working_space(), colorspace);
                exr::write(converted, tmp, type == DataType::Half ? exr::PixelType::Half : exr::PixelType::Float,
                           options.compression);
            }
        } else {
            write_oiio(image, path, tmp, std::move(out), type, colorspace, options);
        }
        if (std::rename(tmp.c_str(), path.c_str()) != 0)
            throw IoError(path, std::string("cannot replace the file: ") + std::strerror(errno));
    } catch (const IoError&) {
        std::remove(tmp.c_str());
        throw;
    } catch (const std::exception& e) {
        std::remove(tmp.c_str());
        throw IoError(path, e.what());
    }
}

std::unique_ptr<BandSource> open_exr_band_source(const std::string& path, const ReadOptions& options) {
    if (!exr::is_exr(path)) return nullptr;
    if (!color::is_identity(colorspace_for(path, options.colorspace, true), working_space())) return nullptr;
    std::unique_ptr<exr::Reader> reader = exr::Reader::open(path);
    if (!reader) return nullptr;
    return std::make_unique<ExrBandSource>(std::move(reader));
}

std::unique_ptr<BandSink> open_exr_band_sink(const std::string& path, const Box& display, const Box& data,
                                             const WriteOptions& options) {
    const std::string ext = extension_of(path);
    if (!is_exr_extension(ext) || data.empty()) return nullptr;
    DataType type = parse_data_type(path, options.data_type, ext);
    if (type != DataType::Half && type != DataType::Float)
        throw IoError(path, "EXR stores half or float, not '" + options.data_type + "'");
    if (!color::is_identity(working_space(), colorspace_for(path, options.colorspace, true))) return nullptr;
    fs::path parent = fs::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
        throw IoError(path, "folder '" + parent.string() + "' does not exist");
    return std::make_unique<ExrBandSink>(path, display, data,
                                         type == DataType::Half ? exr::PixelType::Half : exr::PixelType::Float,
                                         options.compression);
}

std::vector<std::string> colorspaces() { return color::names(); }

}  // namespace comp
