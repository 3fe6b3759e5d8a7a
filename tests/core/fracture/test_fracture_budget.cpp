// The fracture budget (FractureSettings::maxCracksPerStep, maxDivisionPiecesPerStep): no step forms more
// cracks than allowed, the clusters left over are counted and break in later steps (the body still
// comes apart), and the budgeted run is bit-identical on 1, 2 and 4 threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "cleave/body.h"
#include "cleave/thread_pool.h"
#include "pulled_bar.h"

using namespace cleave;

namespace {

constexpr int kSteps = 40;  // the pulled bar cracks within a few steps; 40 leave room for deferred cracks

struct BudgetRun {
  int maxCracks = 0;        // most cracks in one step
  int deferredSteps = 0;    // steps where the budget left clusters over
  int piecesDeferred = 0;   // clusters left over by the piece budget, summed
  int cracks = 0;           // summed over the run
  int groups = 0;           // particle groups at the end
  bool divisionInsideSplitting = true;
  int piecesDivided = 0;    // summed (a crack along existing fracture nodes may divide none)
  std::uint64_t hash = 0;
};

BudgetRun pullBar(int maxCracks, int maxPieces, TaskSystem& tasks = serialTaskSystem()) {
  auto asset = test::pulledBarAsset();
  BodySettings settings = test::pulledBarSettings();
  settings.fracture.deformationLimit = 0.06;  // just above toughness 0.05: several clusters break a step
  settings.fracture.maxSplitsPerStep = 1000000;  // only the two budgets under test bind
  settings.fracture.maxCracksPerStep = maxCracks;
  settings.fracture.maxDivisionPiecesPerStep = maxPieces;
  Body body = Body::create(asset, settings).value();
  test::pullBarEnds(body, *asset);
  BudgetRun r;
  for (int k = 0; k < kSteps; ++k) {
    body.step(1.0 / 60, tasks);
    const StepStats& st = body.lastStepStats();
    r.maxCracks = std::max(r.maxCracks, st.cracks);
    r.cracks += st.cracks;
    r.deferredSteps += st.cracksDeferred > 0 ? 1 : 0;
    r.piecesDeferred += st.piecesDeferred;
    r.divisionInsideSplitting = r.divisionInsideSplitting && st.divisionMs <= st.splittingMs;
    r.piecesDivided += st.piecesDivided;
    EXPECT_EQ(st.cracks, static_cast<int>(body.fractureEvents().size())) << "step " << k;
  }
  body.particleGroupIds(&r.groups);
  r.hash = body.stateHash();
  return r;
}

}  // namespace

TEST(FractureBudget, CracksPerStepAreCappedAndTheRestBreakLater) {
  const BudgetRun free = pullBar(1000000, 1000000000);
  const BudgetRun capped = pullBar(1, 1000000000);
  std::printf("[ budget   ] unlimited: at most %d cracks a step, %d in all, %d groups; capped at 1: %d in all, %d steps "
              "deferred, %d groups\n",
              free.maxCracks, free.cracks, free.groups, capped.cracks, capped.deferredSteps, capped.groups);
  ASSERT_GT(free.maxCracks, 1);  // the scene needs the cap: some step forms several cracks
  EXPECT_EQ(free.deferredSteps, 0);
  EXPECT_EQ(capped.maxCracks, 1);
  EXPECT_GT(capped.deferredSteps, 0);  // the cap was hit, and said so
  EXPECT_GE(capped.groups, 2);         // the deferred clusters still broke: the bar came apart
  EXPECT_EQ(capped.piecesDeferred, 0);  // the piece budget was not the one hit
  EXPECT_GT(capped.piecesDivided, 0);
  EXPECT_GT(free.piecesDivided, 0);
  EXPECT_TRUE(capped.divisionInsideSplitting && free.divisionInsideSplitting);
}

// A piece budget smaller than any crack's region: the first crack of a step always runs, every later
// one waits, and is counted as left over by the piece budget.
TEST(FractureBudget, APieceBudgetLetsOneCrackAStepAndCountsTheRest) {
  const BudgetRun r = pullBar(1000000, 1);
  EXPECT_EQ(r.maxCracks, 1);
  EXPECT_GT(r.piecesDeferred, 0);
  EXPECT_GT(r.deferredSteps, 0);
  EXPECT_GE(r.groups, 2);
}

TEST(FractureBudget, BudgetedRunIsBitIdenticalOnOneTwoAndFourThreads) {
  const BudgetRun serial = pullBar(2, 200);
  for (int threads : {1, 2, 4}) {
    ThreadPoolTaskSystem pool(threads);
    EXPECT_EQ(pullBar(2, 200, pool).hash, serial.hash) << threads << " threads";
  }
}
