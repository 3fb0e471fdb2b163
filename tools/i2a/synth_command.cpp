// i2a synth --config paper|small [--arch imagine2act|diffuser_actor] --seed N -o POLICY
//
// Writes a policy with the paper's sizes (or the golden set's small width-8
// backbone) and seeded random weights; no torch involved.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "model_format/policy_config.h"
#include "model_format/policy_writer.h"
#include "model_format/synthetic_policy.h"
#include "tools/i2a/commands.h"

namespace i2a::cli {
namespace {

int usage() {
  std::fprintf(stderr, "usage: i2a synth --config paper|small [--arch imagine2act|diffuser_actor] [--seed N] -o POLICY\n");
  return 2;
}

}  // namespace

int synth_main(int argc, char** argv) {
  std::string config_name = "paper";
  std::string arch = "imagine2act";
  std::string out;
  uint64_t seed = 0;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--config") == 0 && has_value) {
      config_name = argv[++i];
    } else if (std::strcmp(argv[i], "--arch") == 0 && has_value) {
      arch = argv[++i];
    } else if (std::strcmp(argv[i], "--seed") == 0 && has_value) {
      char* end = nullptr;
      seed = std::strtoull(argv[++i], &end, 10);
      if (*end != '\0') return usage();
    } else if ((std::strcmp(argv[i], "-o") == 0 || std::strcmp(argv[i], "--out") == 0) && has_value) {
      out = argv[++i];
    } else {
      return usage();
    }
  }
  if (out.empty()) return usage();
  model_format::PolicyConfig config;
  if (config_name == "paper") {
    config = model_format::paper_config();
  } else if (config_name == "small") {
    config = model_format::small_config();
  } else {
    std::fprintf(stderr, "i2a synth: unknown --config '%s' (paper or small)\n", config_name.c_str());
    return 2;
  }
  if (arch == "diffuser_actor") {
    config.architecture = model_format::Architecture::kDiffuserActor;
  } else if (arch != "imagine2act") {
    std::fprintf(stderr, "i2a synth: unknown --arch '%s' (imagine2act or diffuser_actor)\n", arch.c_str());
    return 2;
  }
  const auto tensors = model_format::synthesize_tensors(&config, seed);
  const Status st = model_format::write_policy_file(out, config, tensors);
  if (!st.is_ok()) {
    std::fprintf(stderr, "i2a synth: %s\n", st.message().c_str());
    return 1;
  }
  uint64_t params = 0;
  for (const auto& t : tensors) params += t.bytes.size() / 4;
  std::printf("wrote %s: %s config, %s, seed %llu, %zu tensors, %llu parameters\n", out.c_str(), config_name.c_str(),
              arch.c_str(), static_cast<unsigned long long>(seed), tensors.size(), static_cast<unsigned long long>(params));
  return 0;
}

}  // namespace i2a::cli
