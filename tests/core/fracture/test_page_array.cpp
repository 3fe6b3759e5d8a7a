// PageArray: vector semantics, and growth that neither copies nor re-faults the pages it already holds.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdint>
#include <numeric>
#include <utility>
#include <vector>

#include "cleave/body.h"
#include "fracture/page_array.h"
#include "struck_box.h"

namespace cleave {
namespace {

long minorFaults() {
  rusage r{};
  getrusage(RUSAGE_THREAD, &r);
  return r.ru_minflt;
}

TEST(PageArray, KeepsItsContentsThroughGrowthFromSmallToMapped) {
  PageArray<int> a;
  std::vector<int> expected;
  for (int i = 0; i < 300000; ++i) {  // 1.2 MB: from realloc'd blocks into a mapping, grown by mremap
    a.push_back(i * 7 - 3);
    expected.push_back(i * 7 - 3);
  }
  ASSERT_EQ(a.size(), expected.size());
  EXPECT_TRUE(std::equal(a.begin(), a.end(), expected.begin()));
  a.resize(400000, -1);  // the new elements take the value, the old ones stay
  EXPECT_EQ(a[299999], 299999 * 7 - 3);
  EXPECT_EQ(a[300000], -1);
  EXPECT_EQ(a.back(), -1);
  a.resize(10);
  a.resize(20);  // regrown elements are value-initialised, as a vector's
  EXPECT_EQ(a[9], 9 * 7 - 3);
  EXPECT_EQ(a[10], 0);
}

TEST(PageArray, CopiesSwapsAndAssignsLikeAVector) {
  PageArray<std::pair<size_t, size_t>> a;
  for (size_t i = 0; i < 50000; ++i) a.emplace_back(i, 2 * i);
  PageArray<std::pair<size_t, size_t>> b = a;  // a copy of its own
  b[0].first = 99;
  EXPECT_EQ(a[0].first, 0u);
  EXPECT_EQ(b.size(), a.size());
  EXPECT_FALSE(a == b);
  b[0].first = 0;
  EXPECT_TRUE(a == b);
  PageArray<std::pair<size_t, size_t>> c;
  c.swap(b);
  EXPECT_TRUE(b.empty());
  EXPECT_TRUE(c == a);
  const std::vector<int> v{5, 4, 3};
  PageArray<int> d;
  d.assign(v.begin(), v.end());
  d.append(v.begin(), v.end());
  EXPECT_EQ(d.size(), 6u);
  EXPECT_EQ(d[3], 5);
  d.assign(4, 8);
  EXPECT_EQ(d.size(), 4u);
  EXPECT_EQ(d[3], 8);
  PageArray<int> moved = std::move(d);
  EXPECT_EQ(moved.size(), 4u);
  d.push_back(moved[0]);  // a moved-from array is empty and usable
  EXPECT_EQ(d.size(), 1u);
}

// The law the topology pass relies on: growing an array that holds N pages takes page faults for the
// pages grown into only, not for the N it holds (a std::vector's growth copies them into fresh ones).
TEST(PageArray, GrowthFaultsOnlyThePagesGrownInto) {
  constexpr size_t kHeld = 2 << 20;  // 8 MB of int: 2,048 pages
  PageArray<int> a;
  a.resize(kHeld, 1);
  std::vector<int> v(kHeld, 1);
  for (int round = 0; round < 4; ++round) {
    const size_t before = a.size();
    const long f0 = minorFaults();
    a.resize(before + before / 4, 2);  // past its capacity at least once in these rounds
    const long grownPages = static_cast<long>((a.size() - before) * sizeof(int) / 4096) + 2;
    const long faults = minorFaults() - f0;
    // (Slack for a sanitizer's shadow pages, an eighth under ASan; a copying growth takes 5x the new pages here.)
    EXPECT_LE(faults, grownPages * 3 / 2 + 16) << "round " << round << ": " << faults << " faults for " << grownPages << " new pages";
    EXPECT_EQ(a[before - 1], round == 0 ? 1 : 2);
  }
  // The peer that shows the probe counts: a vector grown past its capacity faults every page it copies.
  const long f0 = minorFaults();
  v.resize(v.capacity() + 1);
  EXPECT_GT(minorFaults() - f0, static_cast<long>(kHeld * sizeof(int) / 4096)) << "faults are not counted here";
}


// Mappings are not malloc's, so neither its statistics nor LeakSanitizer would see one kept: the count of
// mapped bytes must return to where it was once the arrays, their copies and moved-to arrays are gone.
TEST(PageArray, EveryMappingIsReturnedWhenItsArraysAreGone) {
  const size_t base = pageArrayMappedBytes();
  {
    PageArray<double> a;
    a.resize(100000, 1.0);  // 800 KB: a mapping, grown by mremap below
    a.resize(300000, 2.0);
    EXPECT_GE(pageArrayMappedBytes(), base + 300000 * sizeof(double));
    PageArray<double> b = a, c;
    c = std::move(b);
    b = c;
    a.swap(c);
  }
  EXPECT_EQ(pageArrayMappedBytes(), base);
}

// The same for a body whose cracks grew its topology arrays into mappings (struck_box.h), and a copy of it.
TEST(PageArray, ABreakingBodyReturnsItsMappings) {
  const size_t base = pageArrayMappedBytes();
  {
    Body body = test::struckBox();
    for (int k = 0; k < 20; ++k) body.step(1.0 / 60);
    ASSERT_GT(body.surfaceFragmentCount(), 1) << "the box did not break";
    EXPECT_GT(pageArrayMappedBytes(), base) << "no topology array grew into a mapping: the test checks nothing";
    Body copy = body;
    copy.step(1.0 / 60);
  }
  EXPECT_EQ(pageArrayMappedBytes(), base);
}

}  // namespace
}  // namespace cleave
