// i2a bench: placeholder until its issue's code lands; replaced by the real command.
#include <cstdio>

#include "tools/i2a/commands.h"

namespace i2a::cli {

int bench_main(int, char**) {
  std::fprintf(stderr, "i2a bench: not built in this version\n");
  return 2;
}

}  // namespace i2a::cli
