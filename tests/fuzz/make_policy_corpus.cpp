// Writes the seed corpus of fuzz_policy_file: the tiny test policy in both
// architectures (run once by hand; the outputs are committed).
#include <cstdio>
#include <fstream>
#include <string>

#include "model_format/synthetic_policy.h"
#include "tests/model_format/policy_test_util.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_policy_corpus DIR\n");
    return 2;
  }
  using namespace i2a::model_format;
  for (auto arch : {Architecture::kImagine2Act, Architecture::kDiffuserActor, Architecture::kImagine2ActVectorToken}) {
    PolicyConfig c = testing::tiny_config();
    c.architecture = arch;
    c.nhist = 1;
    c.embedding_dim = 6;
    c.num_heads = 1;
    auto tensors = synthesize_tensors(&c, 1);
    const auto bytes = serialize_policy(config_to_metadata(c), tensors);
    std::ofstream(std::string(argv[1]) + "/tiny_" + architecture_name(arch) + ".i2a", std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  return 0;
}
