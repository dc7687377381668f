// comp (the command) — losses said once per output (losses.h).
#include "losses.h"

#include <functional>

#include "comp/error.h"

namespace comp::cli {
namespace {

class CheckedSink : public BandSink {
  public:
    CheckedSink(std::unique_ptr<BandSink> sink, std::function<void()> check)
        : sink_(std::move(sink)), check_(std::move(check)) {}
    void write(const Image& band) override { sink_->write(band); }
    void write_exact(const Image& band, ExactPixels& exact) override { sink_->write_exact(band, exact); }
    void commit() override {
        check_();
        sink_->commit();
    }
    std::size_t resident_bytes() const override { return sink_->resident_bytes(); }
    WriteReport report() const override { return sink_->report(); }
    // The check runs at commit, when every band has been read.
    bool writes_in_background() const override { return sink_->writes_in_background(); }

  private:
    std::unique_ptr<BandSink> sink_;
    std::function<void()> check_;
};

std::string nonfinite_text(const ReadInput& in) {
    return in.name + (in.path.empty() ? "" : " (" + in.path + ")") + ": " + std::to_string(in.report.nonfinite) +
           " NaN/Inf values among R, G, B, A";
}

}  // namespace

std::string input_notes(const std::vector<ReadInput>& inputs, bool verbose) {
    std::string out;
    for (const ReadInput& in : inputs) {
        if (in.report.nonfinite > 0) out += "comp: warning: input " + nonfinite_text(in) + " (kept as they are)\n";
        if (verbose && !in.report.part.empty())
            out += "comp: input " + in.name + (in.path.empty() ? "" : " (" + in.path + ")") + ": read " +
                   in.report.part + "\n";
    }
    return out;
}

void refuse_nonfinite(const std::vector<ReadInput>& inputs) {
    for (const ReadInput& in : inputs)
        if (in.report.nonfinite > 0) throw IoError(in.path, "--strict: input " + nonfinite_text(in));
}

std::string output_note(const std::string& path, const WriteReport& report) {
    const std::string lost = report.losses();
    std::string out = lost.empty() ? std::string() : "comp: warning: " + path + ": " + lost + "\n";
    if (!report.dropped.empty()) out += "comp: warning: " + path + ": " + report.dropped + "\n";
    return out;
}

std::string kept_note(const std::string& path, const WriteReport& report) {
    if (!report.depth && report.other_channels.empty()) return {};
    std::string names;
    for (const auto& n : report.other_channels) names += (names.empty() ? "" : " ") + n;
    return path + ": passed through: " + (report.depth ? "Z (float)" : "") +
           (report.depth && !names.empty() ? ", " : "") + names + "\n";
}

std::unique_ptr<BandSink> checked_sink(std::unique_ptr<BandSink> sink, std::function<void()> check) {
    return std::make_unique<CheckedSink>(std::move(sink), std::move(check));
}

}  // namespace comp::cli
