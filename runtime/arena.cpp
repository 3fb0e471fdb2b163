#include "runtime/arena.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <numeric>

namespace i2a::runtime {
namespace {

bool lifetimes_overlap(const BufferRequest& a, const BufferRequest& b) {
  return a.first_phase <= b.last_phase && b.first_phase <= a.last_phase;
}

}  // namespace

BufferId ArenaPlanner::request(std::string name, size_t bytes, int first_phase, int last_phase) {
  requests_.push_back({std::move(name), align_up(std::max<size_t>(bytes, 1)), first_phase, last_phase});
  return static_cast<BufferId>(requests_.size() - 1);
}

size_t ArenaPlanner::plan() {
  const size_t n = requests_.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  // Largest first; ties by request order, so the plan is deterministic.
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return requests_[a].bytes > requests_[b].bytes; });
  offsets_.assign(n, 0);
  std::vector<size_t> placed;
  size_t total = 0;
  for (size_t id : order) {
    const BufferRequest& r = requests_[id];
    // Candidate offsets: 0 and the end of every live, placed buffer.
    std::vector<size_t> candidates{0};
    for (size_t p : placed) {
      if (lifetimes_overlap(r, requests_[p])) candidates.push_back(offsets_[p] + requests_[p].bytes);
    }
    std::sort(candidates.begin(), candidates.end());
    size_t chosen = 0;
    for (size_t c : candidates) {
      bool fits = true;
      for (size_t p : placed) {
        if (!lifetimes_overlap(r, requests_[p])) continue;
        const size_t ps = offsets_[p], pe = ps + requests_[p].bytes;
        if (c < pe && ps < c + r.bytes) {
          fits = false;
          break;
        }
      }
      if (fits) {
        chosen = c;
        break;
      }
    }
    offsets_[id] = chosen;
    placed.push_back(id);
    total = std::max(total, chosen + r.bytes);
  }
  return total;
}

Status ArenaPlanner::check_plan(const std::vector<BufferRequest>& requests, const std::vector<size_t>& offsets) {
  if (offsets.size() != requests.size()) return Status::error("arena plan: not planned");
  for (size_t i = 0; i < requests.size(); ++i) {
    if (offsets[i] % kArenaAlignment != 0) {
      return Status::error("arena plan: buffer '" + requests[i].name + "' is not 64-byte aligned");
    }
    for (size_t j = i + 1; j < requests.size(); ++j) {
      if (!lifetimes_overlap(requests[i], requests[j])) continue;
      const size_t a0 = offsets[i], a1 = a0 + requests[i].bytes;
      const size_t b0 = offsets[j], b1 = b0 + requests[j].bytes;
      if (a0 < b1 && b0 < a1) {
        return Status::error("arena plan: live buffers '" + requests[i].name + "' and '" +
                             requests[j].name + "' overlap");
      }
    }
  }
  return Status::ok();
}

Result<std::unique_ptr<Arena>> Arena::create(size_t bytes) {
  const size_t size = align_up(std::max<size_t>(bytes, kArenaAlignment));
  void* p = std::aligned_alloc(kArenaAlignment, size);
  if (p == nullptr) {
    return Status::error("arena: cannot allocate " + std::to_string(size) + " bytes");
  }
  // Touch every page now so that the first inference does not page-fault
  // its way through the arena (and so that uninitialised reads are zeros).
  std::memset(p, 0, size);
  std::unique_ptr<Arena> arena(new Arena());
  arena->base_ = static_cast<uint8_t*>(p);
  arena->size_ = size;
  return arena;
}

Arena::~Arena() { std::free(base_); }

}  // namespace i2a::runtime
