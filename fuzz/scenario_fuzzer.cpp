// Fuzz harness: the simulator's scenario parser (YAML with range-checked keys,
// enumerations, optional values and cross-key rules).
//
// Input: the scenario file's text. An accepted scenario must serialise with
// scenarioToYaml into text that parses again to the same serialisation, and
// its meta.json object must be valid JSON (clips store it verbatim).
#include "fuzz_support.h"

#include "activelight/sim/scenario.h"

#include <nlohmann/json.hpp>

#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    namespace sim = activelight::sim;
    const std::string text(reinterpret_cast<const char*>(data), size);

    auto scenario = sim::parseScenario(text, "fuzz.yaml");
    if (!scenario) {
        ACTIVELIGHT_FUZZ_CHECK(scenario.error().find("fuzz.yaml") != std::string::npos);
        return 0;
    }
    // Names and labels are UTF-8 by the parser's rules.
    ACTIVELIGHT_FUZZ_CHECK(activelight::fuzz::isValidUtf8(scenario->name));
    for (const std::string& table : scenario->tables) {
        ACTIVELIGHT_FUZZ_CHECK(activelight::fuzz::isValidUtf8(table));
    }

    const std::string yaml = sim::scenarioToYaml(*scenario);
    auto again = sim::parseScenario(yaml, "roundtrip.yaml");
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(again));
    ACTIVELIGHT_FUZZ_CHECK(sim::scenarioToYaml(*again) == yaml);

    const std::string meta = scenario->toMetaJson();
    ACTIVELIGHT_FUZZ_CHECK(nlohmann::json::accept(meta));
    ACTIVELIGHT_FUZZ_CHECK(!scenario->folderName().empty());
    ACTIVELIGHT_FUZZ_CHECK(scenario->jpegQuality() >= 1 && scenario->jpegQuality() <= 100);
    return 0;
}
