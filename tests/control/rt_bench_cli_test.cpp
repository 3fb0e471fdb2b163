// Smoke test of `i2a rt-bench` (a benchmark, not a timed test): a 1 s run
// without real-time privileges requested exits 0 and writes JSON with the
// loop's figures (and cyclictest's, or null where it is not installed);
// bad arguments are usage errors. No figure is checked against a bound.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/test_paths.h"

namespace {

std::string i2a_binary() { return i2a::testing::build_dir() + "/bin/i2a"; }

int run(const std::string& args) {
  const int status = std::system((i2a_binary() + " rt-bench " + args + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(RtBenchCli, RunsAndWritesItsJson) {
  const std::string json = (std::filesystem::temp_directory_path() / "i2a_rt_bench_smoke.json").string();
  std::filesystem::remove(json);
  ASSERT_EQ(run("--duration 1 --rt off --json " + json), 0);
  std::ifstream in(json);
  ASSERT_TRUE(in.good()) << json;
  std::stringstream text;
  text << in.rdbuf();
  const std::string s = text.str();
  for (const char* key : {"\"loop\": {", "\"p50_us\"", "\"p99_us\"", "\"p999_us\"", "\"max_us\"", "\"overruns\"",
                          "\"longest_stall_ms\"", "\"limit_violations\": ", "\"rate_limited_ticks\"", "\"cyclictest\": "}) {
    EXPECT_NE(s.find(key), std::string::npos) << key << " missing in " << s;
  }
  EXPECT_EQ(s.find("nan"), std::string::npos) << s;
  // Balanced braces: a closed object.
  int depth = 0;
  for (char c : s) depth += c == '{' ? 1 : (c == '}' ? -1 : 0);
  EXPECT_EQ(depth, 0) << s;
  std::filesystem::remove(json);
}

TEST(RtBenchCli, BadArgumentsAreUsageErrors) {
  EXPECT_EQ(run("--duration 0"), 2);
  EXPECT_EQ(run("--duration x"), 2);
  EXPECT_EQ(run("--rt sometimes"), 2);
  EXPECT_EQ(run("--model ur5"), 2);
  EXPECT_EQ(run("--frobnicate"), 2);
}

}  // namespace
