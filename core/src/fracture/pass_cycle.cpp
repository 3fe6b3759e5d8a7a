#include "pass_cycle.h"

#include <algorithm>

namespace cleave::fracture_detail {

void PassCycle::start(const std::vector<int>& anchor) {
  last_.assign(anchor.begin(), anchor.end());
  recorded_ = 0;
}

int PassCycle::repeatOf(const std::vector<int>& anchor) {
  if (passes_.size() <= recorded_) passes_.emplace_back();
  std::vector<Change>& changes = passes_[recorded_++];
  changes.clear();
  for (size_t p = 0; p < anchor.size(); ++p)
    if (anchor[p] != last_[p]) {
      changes.push_back({static_cast<int>(p), last_[p], anchor[p]});
      last_[p] = anchor[p];
    }
  // Walking back from the last pass, value_ holds each changed piece's anchor at the start of the pass
  // looked at (its `before` in the earliest change seen); that pass started from the same anchors as
  // this one when no changed piece differs.
  value_.resize(anchor.size());
  seen_.resize(anchor.size(), 0);
  if (++stamp_ == 0) {  // wrapped: start the marks afresh
    std::fill(seen_.begin(), seen_.end(), 0);
    stamp_ = 1;
  }
  long differing = 0;
  for (int j = static_cast<int>(recorded_) - 1; j >= 0; --j) {
    for (const Change& c : passes_[j]) {
      if (seen_[c.piece] == stamp_) differing -= value_[c.piece] != anchor[c.piece];
      seen_[c.piece] = stamp_;
      value_[c.piece] = c.before;
      differing += c.before != anchor[c.piece];
    }
    if (differing == 0) return j;
  }
  return -1;
}

void PassCycle::replay(std::vector<int>& anchor, int from, int to) const {
  for (int j = from; j < to; ++j)
    for (const Change& c : passes_[j]) anchor[c.piece] = c.after;
}

}  // namespace cleave::fracture_detail
