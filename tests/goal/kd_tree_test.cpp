// The exact nearest-neighbour search against brute force: unbounded and
// bounded queries, k-th distance, k-NN and radius search. The bounded query
// once returned an in-bound point that was not the nearest (nanoflann offers
// points within a leaf against a bound read once per leaf).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>
#include <limits>

#include "goal/kd_tree.h"
#include "goal/radius_grid.h"
#include "goal/random.h"
#include "goal/target_normals.h"

namespace i2a::goal {
namespace {

// Points on a noisy spherical shell (radius 0.1 m): leaves hold points at
// similar distances from a query near the shell, where a sloppy bounded
// search goes wrong.
std::vector<Eigen::Vector3d> shell(uint64_t seed, size_t n) {
  SplitMix64 rng(seed);
  std::vector<Eigen::Vector3d> p(n);
  for (auto& q : p) {
    Eigen::Vector3d d(rng.normal(), rng.normal(), rng.normal());
    q = d.normalized() * (0.1 + 0.001 * rng.normal());
  }
  return p;
}

double brute_nearest(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& q, size_t* index) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < pts.size(); ++i) {
    const double d2 = (pts[i] - q).squaredNorm();
    if (d2 < best) {
      best = d2;
      *index = i;
    }
  }
  return best;
}

TEST(KdTree, BoundedAndUnboundedNearestAgreeWithBruteForce) {
  const std::vector<Eigen::Vector3d> pts = shell(7, 20000);
  const KdTree tree(pts);
  SplitMix64 rng(99);
  const double bound = 0.004, bound2 = bound * bound;
  int in_bound = 0;
  for (int k = 0; k < 5000; ++k) {
    const Eigen::Vector3d dir = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized();
    const Eigen::Vector3d q = dir * (0.1 + 0.004 * (rng.uniform() - 0.5));
    size_t bi = 0;
    const double bd2 = brute_nearest(pts, q, &bi);
    size_t ti = 0;
    double td2 = 0;
    tree.nearest(q, &ti, &td2);
    ASSERT_EQ(td2, bd2) << "unbounded query " << k;
    size_t wi = 0;
    double wd2 = 0;
    const bool found = tree.nearest_within(q, bound2, &wi, &wd2);
    ASSERT_EQ(found, bd2 < bound2) << "bounded query " << k;
    if (found) {
      ++in_bound;
      ASSERT_EQ(wd2, bd2) << "bounded query " << k << " returned a point that is not the nearest";
      ASSERT_EQ((pts[wi] - q).squaredNorm(), wd2);
    }
  }
  EXPECT_GT(in_bound, 4000);  // the test exercises the bounded path
}

TEST(KdTree, KnnKthDistanceAndRadiusAgreeWithBruteForce) {
  const std::vector<Eigen::Vector3d> pts = shell(3, 3000);
  const KdTree tree(pts);
  SplitMix64 rng(5);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d q(0.12 * (rng.uniform() - 0.5), 0.12 * (rng.uniform() - 0.5), 0.12 * (rng.uniform() - 0.5));
    std::vector<std::pair<double, size_t>> all;
    for (size_t i = 0; i < pts.size(); ++i) all.emplace_back((pts[i] - q).squaredNorm(), i);
    std::sort(all.begin(), all.end());
    std::vector<size_t> knn;
    tree.knn(q, 8, &knn);
    ASSERT_EQ(knn.size(), 8u);
    for (size_t j = 0; j < 8; ++j) EXPECT_EQ((pts[knn[j]] - q).squaredNorm(), all[j].first) << "query " << k << " rank " << j;
    EXPECT_NEAR(tree.kth_distance(q, 5), std::sqrt(all[4].first), 1e-15);
    const double r = std::sqrt(all[20].first);
    std::vector<std::pair<size_t, double>> within;
    tree.radius(q, r, &within);
    size_t expected = 0;
    for (const auto& a : all) expected += a.first <= r * r ? 1 : 0;
    EXPECT_EQ(within.size(), expected);
    for (size_t j = 1; j < within.size(); ++j) EXPECT_LT(within[j - 1].first, within[j].first);
  }
}

TEST(RadiusGrid, AgreesWithBruteForceWithinItsRadius) {
  const std::vector<Eigen::Vector3d> pts = shell(11, 20000);
  const KdTree tree(pts);
  const double r = 0.004;
  const RadiusGrid grid(pts, r, &tree);
  SplitMix64 rng(12);
  int found = 0;
  for (int k = 0; k < 5000; ++k) {
    // Near the shell, inside it, and far outside the points' box.
    const double scale = k % 5 == 0 ? 3.0 * rng.uniform() : 0.1 + 0.01 * (rng.uniform() - 0.5);
    const Eigen::Vector3d q = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized() * scale;
    size_t bi = 0;
    const double bd2 = brute_nearest(pts, q, &bi);
    for (const double bound : {r, 0.5 * r}) {
      size_t gi = 0;
      double gd2 = 0.0;
      const bool hit = grid.nearest_within(q, bound * bound, &gi, &gd2);
      ASSERT_EQ(hit, bd2 < bound * bound) << "query " << k << " bound " << bound;
      if (hit) {
        ASSERT_EQ(gd2, bd2) << "query " << k;
        ASSERT_EQ(gi, bi) << "query " << k;
        found += bound == r;
      }
    }
  }
  EXPECT_GT(found, 2000);
  // Larger bounds and unbounded queries are the fallback's.
  size_t gi = 0, ti = 0;
  double gd2 = 0.0, td2 = 0.0;
  ASSERT_TRUE(grid.nearest_within(Eigen::Vector3d(0.0, 0.0, 0.13), 0.05 * 0.05, &gi, &gd2));
  ASSERT_TRUE(tree.nearest_within(Eigen::Vector3d(0.0, 0.0, 0.13), 0.05 * 0.05, &ti, &td2));
  EXPECT_EQ(gi, ti);
  grid.nearest(Eigen::Vector3d(0.3, 0.0, 0.0), &gi, &gd2);
  tree.nearest(Eigen::Vector3d(0.3, 0.0, 0.0), &ti, &td2);
  EXPECT_EQ(gi, ti);
  // Non-finite queries find nothing; non-finite points are nobody's neighbour.
  EXPECT_FALSE(grid.nearest_within(Eigen::Vector3d(std::nan(""), 0.0, 0.0), r * r, &gi, &gd2));
  std::vector<Eigen::Vector3d> with_nan = {Eigen::Vector3d(std::nan(""), 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 0.0),
                                           Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0.0, 0.0)};
  const RadiusGrid g2(with_nan, r);
  ASSERT_TRUE(g2.nearest_within(Eigen::Vector3d(0.001, 0.0, 0.0), r * r, &gi, &gd2));
  EXPECT_EQ(gi, 1u);
  EXPECT_FALSE(g2.nearest_within(Eigen::Vector3d(0.01, 0.0, 0.0), r * r, &gi, &gd2));
}

TEST(RadiusGrid, PrunedCellsLoseNoTieOnALattice) {
  // The searches skip cells whose box lies farther than the best so far.
  // On a lattice whose planes are the cell boundaries, a query half a step
  // from a boundary has two nearest points at exactly that distance, one in
  // its own cell and one on the boundary of the next, and the next cell's
  // has the lower index (the lattice is listed from high x down): a
  // skipped cell that could hold an equal point would lose that tie. Steps
  // of 2^-9 m keep every distance exact; every point is there twice.
  const double s = 1.0 / 512.0;
  std::vector<Eigen::Vector3d> pts;
  for (int x = 11; x >= 0; --x) {
    for (int y = 11; y >= 0; --y) {
      for (int z = 11; z >= 0; --z) pts.emplace_back(s * x, s * y, s * z);
    }
  }
  const size_t n = pts.size();
  for (size_t i = 0; i < n; ++i) pts.push_back(pts[i]);
  const RadiusGrid grid(pts, 2.0 * s);  // cells 2 lattice steps wide, from the lattice's corner
  SplitMix64 rng(41);
  std::vector<std::pair<double, uint32_t>> scratch;
  std::vector<size_t> knn;
  int ties = 0;
  for (int k = 0; k < 4000; ++k) {
    // Lattice points moved by half a step along some axes (ties across a
    // cell boundary), and random points, also just outside the lattice.
    Eigen::Vector3d q;
    for (int a = 0; a < 3; ++a) q[a] = std::floor(12.0 * rng.uniform()) + (rng.uniform() < 0.5 ? 0.5 : 0.0);
    if (k % 4 == 3) q = Eigen::Vector3d(13.0 * rng.uniform() - 0.5, 13.0 * rng.uniform() - 0.5, 13.0 * rng.uniform() - 0.5);
    q *= s;
    size_t bi = 0;
    const double bd2 = brute_nearest(pts, q, &bi);
    int equal = 0;
    for (const Eigen::Vector3d& p : pts) equal += (p - q).squaredNorm() == bd2;
    ties += equal > 2;
    for (const double bound : {2.0 * s, 0.9 * s, 0.5 * s}) {
      size_t gi = 0;
      double gd2 = 0.0;
      const bool hit = grid.nearest_within(q, bound * bound, &gi, &gd2);
      ASSERT_EQ(hit, bd2 < bound * bound) << "query " << k << " bound " << bound;
      if (hit) {
        ASSERT_EQ(gd2, bd2) << "query " << k;
        ASSERT_EQ(gi, bi) << "query " << k;
      }
    }
    // k nearest: the same neighbours in the same order as a full sort.
    std::vector<std::pair<double, size_t>> all;
    for (size_t i = 0; i < pts.size(); ++i) all.emplace_back((pts[i] - q).squaredNorm(), i);
    std::sort(all.begin(), all.end());
    if (grid.nearest_k(q, 8, &scratch, &knn)) {
      ASSERT_EQ(knn.size(), 8u);
      for (size_t j = 0; j < 8; ++j) ASSERT_EQ(knn[j], all[j].second) << "query " << k << " neighbour " << j;
    }
  }
  EXPECT_GT(ties, 1000);
}

TEST(RadiusGrid, BoundsBeyondItsRadiusAreStillTheNearest) {
  // The grid answers what lies within its radius and leaves the rest to the
  // tree: at a 4x bound, every answer must be the brute-force nearest.
  const std::vector<Eigen::Vector3d> pts = shell(21, 20000);
  const KdTree tree(pts);
  const double r = 0.004;
  const RadiusGrid grid(pts, r, &tree);
  SplitMix64 rng(22);
  int by_grid = 0, by_tree = 0;
  for (int k = 0; k < 3000; ++k) {
    const Eigen::Vector3d q = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized() * (0.1 + 0.04 * (rng.uniform() - 0.5));
    size_t bi = 0;
    const double bd2 = brute_nearest(pts, q, &bi);
    size_t gi = 0;
    double gd2 = 0.0;
    const bool hit = grid.nearest_within(q, 16.0 * r * r, &gi, &gd2);
    ASSERT_EQ(hit, bd2 < 16.0 * r * r) << "query " << k;
    if (hit) {
      ASSERT_EQ(gd2, bd2) << "query " << k;
      (bd2 < r * r ? by_grid : by_tree) += 1;
    }
  }
  EXPECT_GT(by_grid, 500);  // both paths are exercised
  EXPECT_GT(by_tree, 500);
}

TEST(RadiusGrid, NearestKIsExactOrDeclines) {
  const std::vector<Eigen::Vector3d> pts = shell(31, 20000);
  const RadiusGrid grid(pts, 0.006);
  SplitMix64 rng(32);
  std::vector<std::pair<double, uint32_t>> scratch;
  int answered = 0, declined = 0;
  for (int k = 0; k < 400; ++k) {
    // Cloud points (what the normals ask), points off the shell, far points.
    Eigen::Vector3d q = pts[rng.below(pts.size())];
    if (k % 4 == 1) q *= 1.0 + 0.05 * (rng.uniform() - 0.5);
    if (k % 20 == 3) q = Eigen::Vector3d(0.5, 0.0, 0.0);
    std::vector<std::pair<double, size_t>> all;
    for (size_t i = 0; i < pts.size(); ++i) all.emplace_back((pts[i] - q).squaredNorm(), i);
    std::sort(all.begin(), all.end());
    for (const size_t kk : {size_t{8}, size_t{32}, size_t{400}}) {
      std::vector<size_t> out{12345};
      if (!grid.nearest_k(q, kk, &scratch, &out)) {
        ++declined;
        EXPECT_EQ(out, std::vector<size_t>{12345}) << "a declined query leaves its output alone";
        continue;
      }
      ++answered;
      ASSERT_EQ(out.size(), kk);
      for (size_t j = 0; j < kk; ++j) ASSERT_EQ(out[j], all[j].second) << "query " << k << " k " << kk << " rank " << j;
    }
  }
  EXPECT_GT(answered, 300);  // of 1200: k = 8 and 32 on the shell mostly
  EXPECT_GT(declined, 100);  // far queries and k = 400 go to an exact search
  std::vector<size_t> out;
  EXPECT_FALSE(grid.nearest_k(Eigen::Vector3d(std::nan(""), 0.0, 0.0), 8, &scratch, &out));
}

TEST(TargetNormals, SharedCacheGivesTheSameBitsFromSeveralThreads) {
  // Two threads fill one cache with overlapping requests (as the
  // registration's parallel refinements do); every normal must equal the
  // one a fresh single-threaded cache computes, bit for bit, and be a unit
  // vector normal to the shell.
  const std::vector<Eigen::Vector3d> pts = shell(41, 20000);
  const KdTree tree(pts);
  std::vector<std::vector<size_t>> requests(2);
  SplitMix64 rng(42);
  for (int t = 0; t < 2; ++t) {
    for (int k = 0; k < 6000; ++k) requests[static_cast<size_t>(t)].push_back(rng.below(pts.size() / 2 + static_cast<size_t>(t) * pts.size() / 4));
  }
  TargetNormals shared(tree, 32);
  std::vector<std::vector<Eigen::Vector3d>> got(2);
  std::thread other([&] {
    for (size_t b = 0; b < requests[1].size(); b += 500) {
      const std::vector<size_t> part(requests[1].begin() + static_cast<std::ptrdiff_t>(b), requests[1].begin() + static_cast<std::ptrdiff_t>(b + 500));
      std::vector<Eigen::Vector3d> n;
      shared.lookup(part, 1, &n);
      got[1].insert(got[1].end(), n.begin(), n.end());
    }
  });
  for (size_t b = 0; b < requests[0].size(); b += 500) {
    const std::vector<size_t> part(requests[0].begin() + static_cast<std::ptrdiff_t>(b), requests[0].begin() + static_cast<std::ptrdiff_t>(b + 500));
    std::vector<Eigen::Vector3d> n;
    shared.lookup(part, 2, &n);
    got[0].insert(got[0].end(), n.begin(), n.end());
  }
  other.join();
  for (int t = 0; t < 2; ++t) {
    TargetNormals fresh(tree, 32);
    std::vector<Eigen::Vector3d> want;
    fresh.lookup(requests[static_cast<size_t>(t)], 1, &want);
    ASSERT_EQ(want.size(), got[static_cast<size_t>(t)].size());
    for (size_t j = 0; j < want.size(); ++j) {
      ASSERT_EQ(want[j], got[static_cast<size_t>(t)][j]) << "thread " << t << " request " << j;
      const Eigen::Vector3d& p = pts[requests[static_cast<size_t>(t)][j]];
      EXPECT_NEAR(want[j].norm(), 1.0, 1e-12);
      EXPECT_GT(std::abs(want[j].dot(p.normalized())), 0.7) << "request " << j;
    }
  }
  // Looked up again, nothing is computed twice.
  const size_t before = shared.computed();
  std::vector<Eigen::Vector3d> again;
  shared.lookup(requests[0], 2, &again);
  EXPECT_EQ(shared.computed(), before);
  EXPECT_EQ(again, got[0]);
}

TEST(RadiusGrid, HugeCloudsGetLargerCellsAndStayExact) {
  // 1 km across at a 1 mm radius would be 10^18 cells: the cells grow.
  std::vector<Eigen::Vector3d> pts = shell(4, 2000);
  pts.push_back(Eigen::Vector3d(1000.0, 1000.0, 1000.0));
  pts.push_back(Eigen::Vector3d(-1000.0, -1000.0, -1000.0));
  const RadiusGrid grid(pts, 0.001);
  EXPECT_GT(grid.cell_size(), 0.001);
  SplitMix64 rng(8);
  for (int k = 0; k < 500; ++k) {
    const Eigen::Vector3d q = pts[static_cast<size_t>(k) * 3] + Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 0.0005;
    size_t bi = 0, gi = 0;
    double gd2 = 0.0;
    const double bd2 = brute_nearest(pts, q, &bi);
    const bool hit = grid.nearest_within(q, 1e-6, &gi, &gd2);
    ASSERT_EQ(hit, bd2 < 1e-6);
    if (hit) {
      EXPECT_EQ(gi, bi);
    }
  }
  size_t gi = 0;
  double gd2 = 0.0;
  EXPECT_TRUE(grid.nearest_within(Eigen::Vector3d(1000.0, 1000.0, 1000.0005), 1e-6, &gi, &gd2));
  EXPECT_EQ(gi, pts.size() - 2);
}

}  // namespace
}  // namespace i2a::goal
