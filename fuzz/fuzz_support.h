// Shared helpers of the libFuzzer harnesses: invariant checks that abort (so
// libFuzzer and the replay tests record a crash) and a deterministic
// split-size generator.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

// Every harness defines this entry point (libFuzzer's ABI).
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace activelight::fuzz {

// A broken invariant is a finding: report it and abort like a sanitizer would.
[[noreturn]] inline void fail(const char* file, int line, const char* what)
{
    std::fprintf(stderr, "fuzz invariant failed at %s:%d: %s\n", file, line, what);
    std::abort();
}

#define ACTIVELIGHT_FUZZ_CHECK(cond)                                  \
    do {                                                              \
        if (!(cond)) {                                                \
            ::activelight::fuzz::fail(__FILE__, __LINE__, #cond);     \
        }                                                             \
    } while (false)

// True when `text` is well-formed UTF-8 (no overlongs, surrogates or values
// above U+10FFFF), the encoding JSON requires.
inline bool isValidUtf8(std::string_view text)
{
    std::size_t i = 0;
    while (i < text.size()) {
        const auto c = static_cast<unsigned char>(text[i]);
        std::size_t extra = 0;
        std::uint32_t cp = 0;
        if (c < 0x80) {
            ++i;
            continue;
        } else if (c >= 0xC2 && c <= 0xDF) {
            extra = 1;
            cp = c & 0x1FU;
        } else if (c >= 0xE0 && c <= 0xEF) {
            extra = 2;
            cp = c & 0x0FU;
        } else if (c >= 0xF0 && c <= 0xF4) {
            extra = 3;
            cp = c & 0x07U;
        } else {
            return false;
        }
        if (i + extra >= text.size()) {  // truncated sequence
            return false;
        }
        for (std::size_t k = 1; k <= extra; ++k) {
            const auto cc = static_cast<unsigned char>(text[i + k]);
            if ((cc & 0xC0U) != 0x80U) {
                return false;
            }
            cp = (cp << 6U) | (cc & 0x3FU);
        }
        const bool overlong = (extra == 2 && cp < 0x800) || (extra == 3 && cp < 0x10000);
        if (overlong || (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF) {
            return false;
        }
        i += extra + 1;
    }
    return true;
}

// SplitMix64: tiny, deterministic, good enough to pick chunk sizes.
class SplitMix {
public:
    explicit SplitMix(std::uint64_t seed) : state_(seed) {}
    std::uint64_t next()
    {
        std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
        z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
        z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
        return z ^ (z >> 31U);
    }
    // Uniform-ish in [lo, hi].
    std::size_t between(std::size_t lo, std::size_t hi)
    {
        return lo + static_cast<std::size_t>(next() % (hi - lo + 1));
    }

private:
    std::uint64_t state_;
};

// Chunk sizes for feeding a stream: mostly tiny (1-8 bytes, to cross every
// header boundary), sometimes up to 300 bytes.
inline std::size_t nextChunk(SplitMix& rng, std::size_t remaining)
{
    const std::size_t want = rng.next() % 4 == 0 ? rng.between(1, 300) : rng.between(1, 8);
    return want < remaining ? want : remaining;
}

}  // namespace activelight::fuzz
