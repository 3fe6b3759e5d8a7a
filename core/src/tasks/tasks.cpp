// The TaskSystem interface's defaults and the serial TaskSystem (see tasks.h).
#include "cleave/tasks.h"

#include <algorithm>

namespace cleave {

TaskSystem::~TaskSystem() = default;

int chunkSize(int count, int grainSize, int workerCount) {
  if (grainSize > 0) return grainSize;
  // ~4 chunks per worker balances uneven work without making chunks tiny.
  const long chunks = 4L * std::max(1, workerCount);
  return static_cast<int>(std::max(1L, (static_cast<long>(count) + chunks - 1) / chunks));
}

void SerialTaskSystem::parallelFor(int count, int grainSize, const std::function<void(int, int)>& body) {
  if (count <= 0) return;
  const int grain = chunkSize(count, grainSize, 1);
  for (int begin = 0; begin < count; begin += std::min(grain, count - begin)) {
    body(begin, begin + std::min(grain, count - begin));
  }
}

void TaskSystem::parallelRounds(int rounds, const RoundLoop* loops, int loopCount) {
  for (int round = 0; round < rounds; ++round) {
    for (int l = 0; l < loopCount; ++l) {
      const RoundLoop& loop = loops[l];
      parallelFor(loop.count, loop.grainSize, [&loop, round](int b, int e) { (*loop.body)(round, b, e); });
    }
  }
}

TaskSystem& serialTaskSystem() {
  static SerialTaskSystem instance;
  return instance;
}

}  // namespace cleave
