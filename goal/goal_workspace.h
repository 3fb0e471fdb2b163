// GoalWorkspace: the goal stage's large buffers (the initial view as points,
// about 50 MB at 1024x1024, and the assembly's camera-frame points), kept
// across calls so that a stage run at every episode start maps them once.
// On a VM where first touching a 4 KiB page costs ~12 us, allocating them
// anew each call cost GoalAssembly/1024 over 400 ms (issue 10). The first
// reservation of each buffer is advised to use transparent huge pages
// (MADV_HUGEPAGE; THP in madvise mode) before it is touched.
//
// Not thread-safe: one workspace per concurrent caller. Reuse changes no
// result (tested: same bits as a fresh workspace).
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "goal/point_cloud.h"
#include "goal/scene_points.h"

namespace i2a::goal {

// What both the full stage and the bare assembly prepare from the inputs.
struct GoalPrepared {
  ScenePoints scene;
  std::vector<size_t> anchor_pixels;        // mask and valid depth
  std::vector<size_t> anchor_clean_pixels;  // eroded, no far plane, largest component
  PointCloud centred;                       // reconstruction centred on its box centre, unscaled
};

struct GoalWorkspace {
  GoalPrepared prepared;
  std::vector<Eigen::Vector3d> assembly_cam;  // camera-frame points of P_G, for the projection
  size_t huge_page_advice = 0;                // buffers advised so far (reported by the benchmark)
};

// Advises the kernel to back the 2 MiB-aligned part of [data, data + bytes)
// with huge pages; returns whether it was accepted. Harmless where THP is
// off or unsupported.
bool advise_huge_pages(void* data, size_t bytes);

// Reserves `n` elements; when that allocates, the new block is advised for
// huge pages before anything touches it.
template <typename T>
void reserve_advised(std::vector<T>* v, size_t n, GoalWorkspace* ws) {
  if (v->capacity() >= n) return;
  v->reserve(n);
  if (n * sizeof(T) >= (size_t{4} << 20) && advise_huge_pages(v->data(), v->capacity() * sizeof(T)) && ws != nullptr) ++ws->huge_page_advice;
}

}  // namespace i2a::goal
