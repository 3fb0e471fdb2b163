// Replay driver for fuzz targets in builds without libFuzzer.
//
// usage: fuzz_X CORPUS_DIR [--mutations N] [--seed S]
// Feeds every corpus file to LLVMFuzzerTestOneInput, then N deterministic
// mutations of them (bit flips, byte sets, truncations, insertions, splices)
// drawn from a SplitMix64 stream seeded with S, so a failure is reproducible
// from its printed seed and index. Runs under ASan/UBSan in the sanitizer build.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "common/splitmix64.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

std::vector<uint8_t> mutate(const std::vector<std::vector<uint8_t>>& corpus, i2a::SplitMix64& rng) {
  std::vector<uint8_t> d = corpus[rng.below(corpus.size())];
  const size_t edits = 1 + rng.below(4);
  for (size_t e = 0; e < edits; ++e) {
    switch (rng.below(6)) {
      case 0:
        if (!d.empty()) d[rng.below(d.size())] ^= static_cast<uint8_t>(1u << rng.below(8));
        break;
      case 1:
        if (!d.empty()) d[rng.below(d.size())] = static_cast<uint8_t>(rng.next());
        break;
      case 2:
        d.resize(rng.below(d.size() + 1));
        break;
      case 3: {
        const size_t at = rng.below(d.size() + 1);
        d.insert(d.begin() + static_cast<std::ptrdiff_t>(at), static_cast<uint8_t>(rng.next()));
        break;
      }
      case 4: {  // overwrite 8 bytes with an "interesting" integer
        static const uint64_t kValues[] = {0, 1, 0x7f, 0xff, 0x7fffffff, 0xffffffff,
                                           0x7fffffffffffffffULL, ~0ULL, 64, 4096};
        if (d.size() >= 8) {
          const uint64_t v = kValues[rng.below(std::size(kValues))];
          std::memcpy(d.data() + rng.below(d.size() - 7), &v, 8);
        }
        break;
      }
      default: {  // splice in a piece of another corpus entry
        const auto& other = corpus[rng.below(corpus.size())];
        if (!other.empty() && !d.empty()) {
          const size_t from = rng.below(other.size());
          const size_t len = 1 + rng.below(other.size() - from);
          const size_t at = rng.below(d.size());
          for (size_t i = 0; i < len && at + i < d.size(); ++i) d[at + i] = other[from + i];
        }
        break;
      }
    }
  }
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR [--mutations N] [--seed S]\n", argv[0]);
    return 2;
  }
  size_t mutations = 10000;
  uint64_t seed = 1;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--mutations") == 0) mutations = std::strtoull(argv[i + 1], nullptr, 10);
    if (std::strcmp(argv[i], "--seed") == 0) seed = std::strtoull(argv[i + 1], nullptr, 10);
  }
  std::vector<std::vector<uint8_t>> corpus;
  std::error_code ec;
  if (std::filesystem::is_directory(argv[1], ec)) {
    for (const auto& entry : std::filesystem::directory_iterator(argv[1])) {
      std::ifstream in(entry.path(), std::ios::binary);
      corpus.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
  }
  if (corpus.empty()) corpus.emplace_back();  // still fuzz from the empty input
  for (const auto& c : corpus) LLVMFuzzerTestOneInput(c.data(), c.size());
  i2a::SplitMix64 rng(seed);
  for (size_t i = 0; i < mutations; ++i) {
    const std::vector<uint8_t> d = mutate(corpus, rng);
    LLVMFuzzerTestOneInput(d.data(), d.size());
  }
  std::printf("%s: %zu corpus inputs and %zu mutations (seed %llu) ran clean\n", argv[0],
              corpus.size(), mutations, static_cast<unsigned long long>(seed));
  return 0;
}
