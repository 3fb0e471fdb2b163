// The build's identity: the project version and the commit it was built
// from ("0.1.0+1a2b3c4d5e6f", "-dirty" with uncommitted changes). i2a
// --version prints it, and the flight recorder keeps it, so a replay that
// differs can say whether another build recorded the log.
#pragma once

namespace i2a {

const char* build_id() noexcept;

}  // namespace i2a
