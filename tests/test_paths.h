// Where tests find data: the shared golden data (absent on a user's fresh
// clone: tests skip with a message), the source tree (fixtures/) and the
// build tree (generated policies). Each is the environment variable of the
// same name when set, else the directory CMake configured.
#pragma once

#include <cstdlib>
#include <string>

namespace i2a::testing {

inline std::string env_or(const char* var, const char* fallback) {
  const char* v = std::getenv(var);
  return (v != nullptr && *v != '\0') ? v : fallback;
}

inline std::string shared_dir() { return env_or("I2A_SHARED_DIR", I2A_TEST_SHARED_DIR); }
inline std::string source_dir() { return env_or("I2A_SOURCE_DIR", I2A_TEST_SOURCE_DIR); }
inline std::string build_dir() { return env_or("I2A_BUILD_DIR", I2A_TEST_BUILD_DIR); }

}  // namespace i2a::testing
