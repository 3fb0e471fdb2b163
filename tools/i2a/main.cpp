#include <cstdio>
#include <cstring>

#include "common/build_id.h"
#include "tools/i2a/commands.h"

namespace {

struct Command {
  const char* name;
  int (*main)(int argc, char** argv);
  const char* summary;
};

constexpr Command kCommands[] = {
    {"inspect", i2a::cli::inspect_main, "print a policy file's metadata, tensors and checksums"},
    {"synth", i2a::cli::synth_main, "write a policy of paper or small size with seeded random weights"},
    {"infer", i2a::cli::infer_main, "run one inference: inputs dir -> output_trajectory.npy (--dump: intermediates)"},
    {"goal", i2a::cli::goal_main, "imagined goal: goal RGB / xyz point image, goal cloud and T_obj from a scene"},
    {"register", i2a::cli::register_main, "correspondence-free rigid registration of two PLY clouds"},
    {"check", i2a::cli::check_main, "collision-check an action chunk against a scene before it moves"},
    {"rt-bench", i2a::cli::rt_bench_main, "1 kHz loop wake-up latency next to cyclictest, with inference on the other core"},
    {"move", i2a::cli::move_main, "one joint motion through the 1 kHz loop on the simulator, a Franka (libfranka) or a CAN motor arm"},
    {"bench", i2a::cli::bench_main, "per-stage inference timing, GFLOP/s and share of the measured peak"},
    {"demo", i2a::cli::demo_main, "the task end to end on the simulated Franka: episodes, report, flight logs"},
    {"replay", i2a::cli::replay_main, "re-run a demo episode's flight log and check it bit for bit"},
};

void usage() {
  std::fprintf(stderr, "usage: i2a COMMAND [ARGS] | i2a --version\n\ncommands:\n");
  for (const Command& c : kCommands) std::fprintf(stderr, "  %-10s %s\n", c.name, c.summary);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage();
    return argc < 2 ? 2 : 0;
  }
  if (std::strcmp(argv[1], "--version") == 0) {
    std::printf("i2a %s\n", i2a::build_id());
    return 0;
  }
  for (const Command& c : kCommands) {
    if (std::strcmp(argv[1], c.name) == 0) return c.main(argc - 1, argv + 1);
  }
  std::fprintf(stderr, "i2a: unknown command '%s'\n", argv[1]);
  usage();
  return 2;
}
