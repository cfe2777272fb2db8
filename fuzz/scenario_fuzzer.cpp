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
    const std::string yaml = sim::scenarioToYaml(*scenario);
    auto again = sim::parseScenario(yaml, "roundtrip.yaml");
    ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(again));
    ACTIVELIGHT_FUZZ_CHECK(sim::scenarioToYaml(*again) == yaml);

    // Open finding (docs/fuzzing.md, fuzz/findings/scenario): parseScenario
    // accepts names and table labels that are not UTF-8, and toMetaJson then
    // emits invalid JSON. Checked for UTF-8 texts only until the parser
    // rejects the others; remove the condition when it does.
    bool utf8 = activelight::fuzz::isValidUtf8(scenario->name);
    for (const std::string& table : scenario->tables) {
        utf8 = utf8 && activelight::fuzz::isValidUtf8(table);
    }
    const std::string meta = scenario->toMetaJson();
    ACTIVELIGHT_FUZZ_CHECK(!utf8 || nlohmann::json::accept(meta));
    ACTIVELIGHT_FUZZ_CHECK(!scenario->folderName().empty());
    ACTIVELIGHT_FUZZ_CHECK(scenario->jpegQuality() >= 1 && scenario->jpegQuality() <= 100);
    return 0;
}
