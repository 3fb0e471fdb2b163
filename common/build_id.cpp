#include "common/build_id.h"

#include "i2a_build_id.h"

namespace i2a {

const char* build_id() noexcept { return I2A_BUILD_ID; }

}  // namespace i2a
