// The anchor states the pinch passes of one topology call start from, kept as the changes from pass to
// pass (a few pieces each) rather than a copy per pass, so that a pass starting from the same anchors
// as an earlier one is found. A pass's result depends only on the anchors it starts from (the rest of
// its input is fixed for the call, and the caches it reads are exact), so from such a repeat on the
// passes cycle (adoption moving pieces back and forth) and the last pass the cap allows is known.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace cleave::fracture_detail {

class PassCycle {
 public:
  // Before the first pass: the anchors it starts from.
  void start(const std::vector<int>& anchor);
  // At the start of each later pass: records how the last pass changed the anchors and returns the
  // earlier pass (the latest, if several) that started from the same anchors as this one, or −1.
  int repeatOf(const std::vector<int>& anchor);
  // `anchor` holds the state pass `from` started from: sets it to the state pass `to` started from
  // (from ≤ to ≤ the passes recorded), replaying the recorded changes.
  void replay(std::vector<int>& anchor, int from, int to) const;

 private:
  struct Change {
    int piece, before, after;
  };
  std::vector<int> last_;                    // the anchors the last pass started from
  std::vector<std::vector<Change>> passes_;  // per recorded pass: the anchors it changed
  std::size_t recorded_ = 0;                     // passes recorded (passes_ keeps its storage)
  std::vector<int> value_;                   // per piece, in repeatOf: its anchor at the pass looked at
  std::vector<std::uint32_t> seen_;          // per piece: value_ valid when equal to stamp_
  std::uint32_t stamp_ = 0;
};

}  // namespace cleave::fracture_detail
