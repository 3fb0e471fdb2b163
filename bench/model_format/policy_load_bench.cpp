// Load time of a policy file: PolicyFile::open() with every check on, from a
// warm page cache and from a cold one (the file's pages evicted with
// posix_fadvise(DONTNEED) before each run), against the baseline of just
// reading the file's bytes once (the I/O and page-fault floor).
//
// usage: policy_load_bench POLICY [--runs N]
// Prints median, p99 and worst case of each, and the ratio to the baseline.
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "model_format/policy_file.h"

namespace {

using Clock = std::chrono::steady_clock;

void evict(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return;
  fdatasync(fd);
  posix_fadvise(fd, 0, 0, POSIX_FADV_DONTNEED);
  ::close(fd);
}

// Touches every page of the file through a private mapping: the floor any
// validating loader pays.
double read_all_ms(const std::string& path) {
  const auto t0 = Clock::now();
  const int fd = ::open(path.c_str(), O_RDONLY);
  const off_t size = lseek(fd, 0, SEEK_END);
  auto* p = static_cast<const volatile uint8_t*>(mmap(nullptr, static_cast<size_t>(size), PROT_READ, MAP_PRIVATE, fd, 0));
  ::close(fd);
  uint8_t sum = 0;
  for (off_t i = 0; i < size; i += 4096) sum = static_cast<uint8_t>(sum + p[i]);
  munmap(const_cast<uint8_t*>(p), static_cast<size_t>(size));
  if (sum == 0x5a) std::printf(" ");
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

double open_ms(const std::string& path, const i2a::model_format::OpenOptions& options) {
  const auto t0 = Clock::now();
  auto file = i2a::model_format::PolicyFile::open(path, options);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!file.is_ok()) {
    std::fprintf(stderr, "%s\n", file.status().message().c_str());
    std::exit(1);
  }
  return ms;
}

struct Stats { double median, p99, worst; };
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {v[v.size() / 2], v[std::min(v.size() - 1, v.size() * 99 / 100)], v.back()};
}

void report(const char* what, const std::vector<double>& v, double baseline) {
  const Stats s = stats(v);
  std::printf("  %-40s median %8.2f ms  p99 %8.2f ms  worst %8.2f ms  (%.2fx baseline)\n", what, s.median, s.p99, s.worst,
              s.median / baseline);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: policy_load_bench POLICY [--runs N]\n");
    return 2;
  }
  const std::string path = argv[1];
  int runs = 20;
  if (argc == 4 && std::strcmp(argv[2], "--runs") == 0) runs = std::atoi(argv[3]);
  std::vector<double> base_warm, base_cold, warm, cold, warm_nodata;
  i2a::model_format::OpenOptions no_data_checks;
  no_data_checks.verify_data_checksum = false;
  no_data_checks.check_finite = false;
  for (int i = 0; i < runs; ++i) {
    evict(path);
    base_cold.push_back(read_all_ms(path));
    base_warm.push_back(read_all_ms(path));
    evict(path);
    cold.push_back(open_ms(path, {}));
    warm.push_back(open_ms(path, {}));
    warm_nodata.push_back(open_ms(path, no_data_checks));
  }
  const double cold_floor = stats(base_cold).median;
  const double warm_floor = stats(base_warm).median;
  std::printf("policy_load_bench %s, %d runs\n", path.c_str(), runs);
  report("baseline: touch every page, cold", base_cold, cold_floor);
  report("baseline: touch every page, warm", base_warm, warm_floor);
  report("open + validate all, cold cache", cold, cold_floor);
  report("open + validate all, warm cache", warm, warm_floor);
  report("open, no data checksum/finite scan, warm", warm_nodata, warm_floor);
  return 0;
}
