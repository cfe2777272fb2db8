// Fuzz harness: the agent's configuration parser (YAML or JSON text with typed,
// range-checked keys, operator keys in hex and the listen address).
//
// Input: the configuration file's text. An accepted configuration must pass
// its own validation; a rejected one must say why and name the file.
#include "fuzz_support.h"

#include "activelight/agent/config.h"


#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    namespace agent = activelight::agent;
    const std::string text(reinterpret_cast<const char*>(data), size);
    const std::string origin = "fuzz.yaml";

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
