// StepLog: every timed step of one run (wall time and the core's per-phase split), summarised as the
// benchmark targets need it (docs/performance.md): median, p10, p90 of the step, median per phase, and
// the share of fracture-surface generation (splitting + fracture-surface vertices + surface rebuild)
// per step, with the worst step.
#pragma once

#include <string>
#include <vector>

#include "cleave/body.h"
#include "harness.h"

namespace cleave::bench {

struct LoggedStep {
  double totalMs = 0;   // wall time of the whole step (core body, or whole Bullet world)
  StepStats core;       // the core's phases (of the last substep when inside Bullet)
  double bulletMs = 0;  // whole-world step minus the core phases (0 for a core-only run)
  double surfaceShare() const;  // (splitting + fracture vertices + surface rebuild) / total
};

class StepLog {
 public:
  void add(const LoggedStep& s) { steps_.push_back(s); }
  const std::vector<LoggedStep>& steps() const { return steps_; }
  Summary total() const;
  double medianOf(double LoggedStep::*field) const;
  double medianPhase(double StepStats::*field) const;
  // Largest surface share over the run and its step index (into steps()).
  double worstSurfaceShare(int* index = nullptr) const;
  double medianSurfaceShare() const;

  // "median,p10,p90,max,predict,shape_matching,fracture_detection,splitting,fracture_vertices,
  //  surface_rebuild,bullet,surface_share_median,surface_share_worst,worst_step" (ms and fractions).
  static std::string header();
  std::string fields() const;

 private:
  std::vector<LoggedStep> steps_;
};

}  // namespace cleave::bench
