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

#include <dlfcn.h>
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
#include "io_detail.h"

namespace comp {
namespace fs = std::filesystem;

// The policy's building blocks, shared with the OpenImageIO plugin (io_detail.h).
namespace detail {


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

// ---------------------------------------------------------------- writing


bool is_exr_extension(const std::string& ext) { return ext == "exr" || ext == "sxr" || ext == "mxr"; }

DataType parse_data_type(const std::string& path, const std::string& name, const std::string& ext) {
    if (name.empty()) return is_exr_extension(ext) ? DataType::Half : ext == "hdr" ? DataType::Float : DataType::UInt8;
    if (name == "uint8") return DataType::UInt8;
    if (name == "uint16") return DataType::UInt16;
    if (name == "half") return DataType::Half;
    if (name == "float") return DataType::Float;
    throw IoError(path, "unknown data type '" + name + "' (known: uint8, uint16, half, float)");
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

// Finds libcomp_oiio.so beside the libcomp that is running (build tree and install alike).
const OiioPlugin& oiio() {
    static const OiioPlugin* plugin = [] {
        Dl_info self{};
        std::string dir;
        if (dladdr(reinterpret_cast<void*>(&working_space), &self) && self.dli_fname)
            dir = fs::path(self.dli_fname).parent_path().string();
        const std::string file = (dir.empty() ? std::string() : dir + "/") + "libcomp_oiio.so";
        void* handle = dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) throw Error("cannot load comp's OpenImageIO support " + file + ": " + dlerror());
        auto entry = reinterpret_cast<const OiioPlugin* (*)()>(dlsym(handle, "comp_oiio_plugin"));
        if (!entry) throw Error(file + ": no comp_oiio_plugin entry point");
        return entry();
    }();
    return *plugin;
}

}  // namespace detail

using namespace detail;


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

namespace detail {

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
    return oiio().read(path, options, report);
}

}  // namespace detail

void write(const Image& image, const std::string& path, const WriteOptions& options) {
    const std::string ext = extension_of(path);
    if (ext.empty()) throw IoError(path, "no file extension to choose an image format by");
    fs::path parent = fs::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
        throw IoError(path, "folder '" + parent.string() + "' does not exist");
    DataType type = parse_data_type(path, options.data_type, ext);
    const bool is_exr = is_exr_extension(ext);
    if (is_exr) {
        if (type != DataType::Half && type != DataType::Float)
            throw IoError(path, "EXR stores half or float, not '" + options.data_type + "'");
        try {
            exr::check_compression(options.compression);
        } catch (const Error& e) {
            throw IoError(path, e.what());
        }
    } else {
        oiio().check_writer(path, ext);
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
            oiio().write(image, path, tmp, type, colorspace, options);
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
