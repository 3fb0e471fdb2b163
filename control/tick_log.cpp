#include "control/tick_log.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

namespace i2a::control {

Status write_tick_csv(const std::string& path, const std::string& reason, std::span<const TickRecord> records,
                      int64_t total) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return Status::error("tick log '" + path + "': cannot open: " + std::strerror(errno));
  std::fprintf(f, "# %s\n# last %zu of %lld ticks\ntick,elapsed,chunk,mode,limited,dropped", reason.c_str(), records.size(),
               static_cast<long long>(total));
  for (const char* name : {"q", "q_c", "dq_c"}) {
    for (int j = 1; j <= robot::kArmDof; ++j) std::fprintf(f, ",%s%d", name, j);
  }
  std::fprintf(f, "\n");
  for (const TickRecord& r : records) {
    std::fprintf(f, "%lld,%d,%llu,%d,%d,%d", static_cast<long long>(r.tick), r.elapsed,
                 static_cast<unsigned long long>(r.chunk_id), r.mode, r.limited, r.dropped);
    for (const auto* v : {&r.q, &r.q_c, &r.dq_c}) {
      for (double x : *v) std::fprintf(f, ",%.17g", x);
    }
    std::fprintf(f, "\n");
  }
  const bool ok = std::fflush(f) == 0;
  std::fclose(f);
  if (!ok) return Status::error("tick log '" + path + "': write failed");
  return Status::ok();
}

Status TickLog::write_csv(const std::string& path, const std::string& reason) const {
  std::vector<TickRecord> records;
  records.reserve(static_cast<size_t>(size()));
  for (int i = 0; i < size(); ++i) records.push_back(at(i));
  return write_tick_csv(path, reason, records, next_);
}

}  // namespace i2a::control
