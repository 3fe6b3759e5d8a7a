// A Body's internal state, for the core's own modules and white-box tests (not a public header).
#pragma once

#include "body/body_state.h"
#include "cleave/body.h"

namespace cleave {

struct BodyInternals {
  static BodyState& state(Body& body) { return *body.state_; }
  static const BodyState& state(const Body& body) { return *body.state_; }
};

}  // namespace cleave
