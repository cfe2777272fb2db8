// Fuzz harness: a clip's labels.csv reader (strict header, one row per frame,
// ranges and the obstacle/kind/distance rules).
//
// Input: the labels.csv file's bytes, parsed from memory by parseLabels, the
// parser readLabels runs after its bounded file read (the file reader's own
// checks are unit-tested in tests/media). Accepted rows must obey the
// format's rules and survive formatLabels (what writeLabels writes) +
// parseLabels (times to 3 decimals, distances to 2).
#include "fuzz_support.h"

#include "activelight/media/clip.h"

#include <cmath>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    namespace media = activelight::media;
    static const std::string source = "fuzz-input/labels.csv";
    static const std::string rewritten = "fuzz-output/labels.csv";

    auto rows = media::parseLabels(std::string_view(reinterpret_cast<const char*>(data), size), source);
    if (!rows) {
        ACTIVELIGHT_FUZZ_CHECK(rows.error().find(source) != std::string::npos);
        return 0;
    }
    double previousT = 0.0;
    for (std::size_t i = 0; i < rows->size(); ++i) {
        const media::LabelRow& row = (*rows)[i];
        ACTIVELIGHT_FUZZ_CHECK(row.frame == static_cast<int>(i));
        ACTIVELIGHT_FUZZ_CHECK(std::isfinite(row.tS) && row.tS >= previousT);
        ACTIVELIGHT_FUZZ_CHECK(row.obstacle ? (row.kind == "positive" || row.kind == "negative") : row.kind == "none");
        ACTIVELIGHT_FUZZ_CHECK(!row.distanceM || (row.obstacle && std::isfinite(*row.distanceM)));
        previousT = row.tS;
    }
    auto written = media::formatLabels(*rows, rewritten);
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(written));
    auto again = media::parseLabels(*written, rewritten);
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(again));
    ACTIVELIGHT_FUZZ_CHECK(again->size() == rows->size());
    for (std::size_t i = 0; i < rows->size(); ++i) {
        const media::LabelRow& a = (*rows)[i];
        const media::LabelRow& b = (*again)[i];
        ACTIVELIGHT_FUZZ_CHECK(a.frame == b.frame && a.obstacle == b.obstacle && a.kind == b.kind);
        ACTIVELIGHT_FUZZ_CHECK(std::fabs(a.tS - b.tS) <= 0.0005 + 1e-9 * a.tS);
        ACTIVELIGHT_FUZZ_CHECK(a.distanceM.has_value() == b.distanceM.has_value());
        if (a.distanceM) {
            ACTIVELIGHT_FUZZ_CHECK(std::fabs(*a.distanceM - *b.distanceM) <= 0.005 + 1e-9 * *a.distanceM);
        }
    }
    return 0;
}
