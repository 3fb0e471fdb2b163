// i2a check: placeholder until its issue's code lands; replaced by the real command.
#include <cstdio>

#include "tools/i2a/commands.h"

namespace i2a::cli {

int check_main(int, char**) {
  std::fprintf(stderr, "i2a check: not built in this version\n");
  return 2;
}

}  // namespace i2a::cli
