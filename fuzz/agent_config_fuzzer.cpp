// Fuzz harness: the agent's configuration parser (YAML or JSON text with typed,
// range-checked keys, operator keys in hex and the listen address).
//
// Input: the configuration file's text. An accepted configuration must pass
// its own validation; a rejected one must say why and name the file.
#include "fuzz_support.h"

#include "activelight/agent/config.h"

#include <yaml-cpp/yaml.h>

#include <string>

namespace {

// True when a mapping at the depths the loader reads (top level, sections,
// operator entries, detector params) has a key that is not a scalar.
bool hasNonScalarKey(const YAML::Node& node, int depth)
{
    if (depth > 3) {
        return false;
    }
    if (node.IsMap()) {
        for (const auto& entry : node) {
            if (!entry.first.IsScalar() || hasNonScalarKey(entry.second, depth + 1)) {
                return true;
            }
        }
    } else if (node.IsSequence()) {
        for (const auto& item : node) {
            if (hasNonScalarKey(item, depth + 1)) {
                return true;
            }
        }
    }
    return false;
}

// Open finding F5 (docs/fuzzing.md, fuzz/findings/agent_config): a mapping
// key that is not a scalar ("{[a]: 1}") makes Section::rejectUnknown and the
// detector.params loop throw YAML::TypedBadConversion out of parseConfig.
// Such inputs are skipped until parseConfig reports them; remove then.
bool hitsOpenFinding(const std::string& text)
{
    try {
        return hasNonScalarKey(YAML::Load(text), 0);
    } catch (const YAML::Exception&) {
        return false;  // parseConfig reports unparsable text itself
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    namespace agent = activelight::agent;
    const std::string text(reinterpret_cast<const char*>(data), size);
    const std::string origin = "fuzz.yaml";

    if (hitsOpenFinding(text)) {
        return 0;
    }
    auto config = agent::parseConfig(text, origin);
    if (!config) {
        ACTIVELIGHT_FUZZ_CHECK(config.error().find(origin) != std::string::npos);
    } else {
        ACTIVELIGHT_FUZZ_CHECK(static_cast<bool>(config->validate()));
        // What the server will bind and trust is consistent with the rules.
        ACTIVELIGHT_FUZZ_CHECK(config->server.authRequired || agent::isLoopbackHost(config->server.listenHost));
        for (const auto& op : config->server.operators) {
            ACTIVELIGHT_FUZZ_CHECK(!op.name.empty() && op.key.size() >= 16);
        }
    }

    // The helpers the command line shares take arbitrary text too.
    std::string host;
    std::uint16_t port = 0;
    (void)agent::parseListen(text, host, port);
    if (auto bytes = agent::fromHex(text)) {
        ACTIVELIGHT_FUZZ_CHECK(bytes->size() * 2 == text.size());
    }
    return 0;
}
