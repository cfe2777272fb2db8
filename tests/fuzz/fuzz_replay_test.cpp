// Replays one fuzz harness' seed corpus and deterministic mutations of it
// through the harness' LLVMFuzzerTestOneInput, so the normal (g++) test suite
// exercises every harness and its invariants without clang or libFuzzer.
// Built once per harness (tests/fuzz/CMakeLists.txt); a broken invariant or a
// crash aborts the test binary.
#include "fuzz_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

// Mutations per seed file; with ~10 seeds a harness replays a few thousand inputs.
constexpr int kMutationsPerSeed = 300;
// libFuzzer's default -max_len; mutations never grow inputs beyond it.
constexpr std::size_t kMaxLen = 4096;

std::vector<Bytes> loadDir(const fs::path& dir)
{
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.is_regular_file()) {
            files.push_back(entry.path());
        }
    }
    std::sort(files.begin(), files.end());  // deterministic order
    std::vector<Bytes> out;
    for (const auto& path : files) {
        std::ifstream in(path, std::ios::binary);
        out.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    return out;
}

// The checked-in seed corpus, or ACTIVELIGHT_FUZZ_REPLAY_DIR when set (to
// replay a finding or a libFuzzer work corpus without clang).
fs::path corpusDir()
{
    const char* dir = std::getenv("ACTIVELIGHT_FUZZ_REPLAY_DIR");
    return dir != nullptr && *dir != '\0' ? fs::path(dir) : fs::path(ACTIVELIGHT_FUZZ_CORPUS);
}

void run(const Bytes& input)
{
    // libFuzzer passes a valid (non-null) pointer even for empty inputs.
    static const std::uint8_t empty = 0;
    LLVMFuzzerTestOneInput(input.empty() ? &empty : input.data(), input.size());
}

// One of libFuzzer's basic mutations, chosen by the generator.
void mutate(Bytes& data, const std::vector<Bytes>& seeds, activelight::fuzz::SplitMix& rng)
{
    static constexpr std::uint8_t kInteresting[] = {0x00, 0x01, 0x7F, 0x80, 0xFF, 0xA5, 0x5A,
                                                    '\n', ':',  '{',  '[',  ',',  '"',  '-'};
    const std::size_t n = data.size();
    switch (rng.next() % 7) {
    case 0:  // flip a bit
        if (n > 0) {
            data[rng.between(0, n - 1)] ^= static_cast<std::uint8_t>(1U << rng.between(0, 7));
        }
        break;
    case 1:  // set a byte to a boundary or syntax value
        if (n > 0) {
            data[rng.between(0, n - 1)] = kInteresting[rng.between(0, std::size(kInteresting) - 1)];
        }
        break;
    case 2:  // insert a random byte
        data.insert(data.begin() + static_cast<std::ptrdiff_t>(rng.between(0, n)),
                    static_cast<std::uint8_t>(rng.next()));
        break;
    case 3:  // erase a range
        if (n > 0) {
            const std::size_t at = rng.between(0, n - 1);
            const std::size_t len = rng.between(1, std::min<std::size_t>(8, n - at));
            data.erase(data.begin() + static_cast<std::ptrdiff_t>(at),
                       data.begin() + static_cast<std::ptrdiff_t>(at + len));
        }
        break;
    case 4:  // truncate
        data.resize(rng.between(0, n));
        break;
    case 5:  // duplicate a range in place
        if (n > 0) {
            const std::size_t at = rng.between(0, n - 1);
            const std::size_t len = rng.between(1, std::min<std::size_t>(32, n - at));
            const Bytes chunk(data.begin() + static_cast<std::ptrdiff_t>(at),
                              data.begin() + static_cast<std::ptrdiff_t>(at + len));
            data.insert(data.begin() + static_cast<std::ptrdiff_t>(rng.between(0, n)), chunk.begin(), chunk.end());
        }
        break;
    default: {  // splice: a prefix of this input, a suffix of another seed
        const Bytes& other = seeds[rng.between(0, seeds.size() - 1)];
        data.resize(rng.between(0, n));
        const std::size_t from = other.empty() ? 0 : rng.between(0, other.size() - 1);
        data.insert(data.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
        break;
    }
    }
    if (data.size() > kMaxLen) {
        data.resize(kMaxLen);
    }
}

TEST(FuzzReplay, SeedCorpusRunsClean)
{
    const auto seeds = loadDir(corpusDir());
    ASSERT_FALSE(seeds.empty()) << "corpus " << corpusDir() << " is empty";
    if (std::getenv("ACTIVELIGHT_FUZZ_REPLAY_DIR") == nullptr) {
        EXPECT_GE(seeds.size(), 3U) << "seed corpus " << corpusDir() << " is too small";
    }
    for (const Bytes& seed : seeds) {
        run(seed);
    }
}

TEST(FuzzReplay, DeterministicMutationsRunClean)
{
    const auto seeds = loadDir(corpusDir());
    ASSERT_FALSE(seeds.empty());
    activelight::fuzz::SplitMix rng(0xAC71CE11ULL);
    std::size_t inputs = 0;
    for (const Bytes& seed : seeds) {
        Bytes current = seed;
        for (int i = 0; i < kMutationsPerSeed; ++i) {
            // Stack 1-4 mutations; restart from the seed now and then so
            // inputs stay close enough to valid to reach deep code.
            if (rng.next() % 8 == 0) {
                current = seed;
            }
            const std::size_t stacked = rng.between(1, 4);
            for (std::size_t m = 0; m < stacked; ++m) {
                mutate(current, seeds, rng);
            }
            run(current);
            ++inputs;
        }
    }
    EXPECT_EQ(inputs, seeds.size() * kMutationsPerSeed);
}

TEST(FuzzReplay, EmptyAndTinyInputsRunClean)
{
    run({});
    for (int b = 0; b < 256; ++b) {
        run({static_cast<std::uint8_t>(b)});
        run({static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(b)});
    }
}

}  // namespace
