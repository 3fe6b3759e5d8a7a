// FractureSettings::crackSpread: a crack goes on through the clusters straddling its plane beyond the broken
// cluster's overlaps. On the pulled bar (one crack a step), the first crack splits more clusters the further it
// spreads, a crack spread through the whole bar cuts it in two in the step it forms (the paper's rule leaves
// it joined), the split budget still binds, and the run is bit-identical on 1, 2 and 4 threads.
#include <gtest/gtest.h>

#include <cstdio>

#include "cleave/body.h"
#include "cleave/thread_pool.h"
#include "pulled_bar.h"

using namespace cleave;

namespace {

struct FirstCrack {
  int step = -1;           // the step of the first crack
  int clustersSplit = 0;   // by it
  int groupsThen = 0;      // particle groups right after it
  std::uint64_t hash = 0;  // state after 20 steps
};

FirstCrack pull(int spread, int maxSplits = 64, TaskSystem& tasks = serialTaskSystem()) {
  auto asset = test::pulledBarAsset();
  BodySettings settings = test::pulledBarSettings();
  settings.fracture.maxCracksPerStep = 1;
  settings.fracture.maxSplitsPerStep = maxSplits;
  settings.fracture.crackSpread = spread;
  Body body = Body::create(asset, settings).value();
  test::pullBarEnds(body, *asset);
  FirstCrack r;
  for (int k = 0; k < 20; ++k) {
    body.step(1.0 / 60, tasks);
    if (r.step < 0 && !body.fractureEvents().empty()) {
      r.step = k;
      r.clustersSplit = body.fractureEvents()[0].clustersSplit;
      body.particleGroupIds(&r.groupsThen);
    }
  }
  r.hash = body.stateHash();
  return r;
}

}  // namespace

TEST(CrackSpread, TheFirstCrackSplitsMoreClustersTheFurtherItSpreads) {
  const FirstCrack paper = pull(0), one = pull(1), through = pull(1000);
  std::printf("[crack spread] first crack at step %d: spread 0 splits %d clusters (%d groups), 1: %d (%d), 1000: %d (%d)\n",
              paper.step, paper.clustersSplit, paper.groupsThen, one.clustersSplit, one.groupsThen,
              through.clustersSplit, through.groupsThen);
  ASSERT_GE(paper.step, 0);
  EXPECT_EQ(one.step, paper.step);  // the detection is the same; only the crack's reach differs
  EXPECT_EQ(through.step, paper.step);
  EXPECT_GT(one.clustersSplit, paper.clustersSplit);
  EXPECT_GE(through.clustersSplit, one.clustersSplit);
  EXPECT_EQ(paper.groupsThen, 1);    // the paper's rule: the clusters beyond the overlaps hold the bar together
  EXPECT_EQ(through.groupsThen, 2);  // spread through the bar, the one crack cuts it in two
}

TEST(CrackSpread, TheSplitBudgetStillBinds) {
  const FirstCrack capped = pull(1000, 5);
  EXPECT_GE(capped.step, 0);
  EXPECT_LE(capped.clustersSplit, 5);
}

TEST(CrackSpread, BitIdenticalOnOneTwoAndFourThreads) {
  const std::uint64_t serial = pull(2).hash;
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    EXPECT_EQ(pull(2, 64, pool).hash, serial) << threads << " threads";
  }
}

TEST(CrackSpread, OutOfRangeIsRefusedByName) {
  BodySettings s;
  s.fracture.crackSpread = -1;
  const Result<void> r = validateSettings(s);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("fracture.crackSpread"), std::string::npos) << r.error();
}
