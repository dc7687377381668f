// comp — deep EXRs merged and flattened band by band (comp/deep.h: merge_flatten_files):
// every input's sample counts, then for each band of rows its samples, merged, flattened
// and written (one band written while the next is read), so peak memory is the counts plus
// a few bands whatever the frame size.
#include <future>
#include <memory>

#include "comp/deep.h"
#include "comp/error.h"
#include "comp/stream.h"

namespace comp {

void merge_flatten_files(const std::vector<std::string>& inputs, const std::string& output,
                         const WriteOptions& options) {
    if (inputs.empty()) throw Error("merge_flatten_files: no inputs");
    std::vector<std::unique_ptr<DeepReader>> readers;
    Box data;
    for (const std::string& path : inputs) {
        readers.push_back(std::make_unique<DeepReader>(path));
        if (!(readers.back()->display() == readers.front()->display()))
            throw IoError(path, "display window " + to_string(readers.back()->display()) + " differs from " +
                                    inputs.front() + "'s " + to_string(readers.front()->display()));
        data = hull(data, readers.back()->data());
    }
    const Box display = readers.front()->display();
    std::unique_ptr<BandSink> sink = open_band_sink(output, display, data, options);
    constexpr int rows = 64;
    DeepImage merged, last, next;  // reused from band to band
    // Each flat band is written (compressed on OpenEXR's threads) while the next is read
    // and merged: the two cores are not left waiting on the other stage.
    Image flat;
    std::future<void> writing;
    for (int y0 = data.y0; y0 < data.y1; y0 += rows) {
        const Box band{data.x0, y0, data.x1, std::min(data.y1, y0 + rows)};
        // All but the last merged as deep images; the last merged and flattened in one step,
        // over the band's whole rows (the sink takes whole rows of the union).
        if (readers.size() == 1) merged.reset(display, band, std::vector<std::uint32_t>(std::size_t(band.area()), 0));
        else readers[0]->read_rows(band.y0, band.y1, merged);
        for (std::size_t i = 1; i + 1 < readers.size(); ++i) {
            readers[i]->read_rows(band.y0, band.y1, next);
            merged = deep_merge(merged, next);
        }
        readers.back()->read_rows(band.y0, band.y1, last);
        Image next_flat = flatten_merge(merged, last, band);
        if (writing.valid()) writing.get();  // rethrows what the write threw
        flat = std::move(next_flat);
        writing = std::async(std::launch::async, [&] { sink->write(flat); });
    }
    if (writing.valid()) writing.get();
    sink->commit();
}

}  // namespace comp
