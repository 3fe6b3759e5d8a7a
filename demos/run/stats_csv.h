// stats.csv: one row per Bullet step — wall time by phase (the core's StepStats summed over the
// bodies, plus Bullet and coupling), clusters, fragments, fracture events, and how many bodies are
// frozen (quarantined) or asleep in Bullet at the end of the step.
#pragma once

#include <cstdio>
#include <string>

#include "cleave/result.h"
#include "scene_world.h"

namespace cleave::run {

class StatsCsv {
 public:
  static Result<StatsCsv> open(const std::string& path);
  StatsCsv(StatsCsv&& o) noexcept : file_(o.file_), path_(std::move(o.path_)) { o.file_ = nullptr; }
  StatsCsv(const StatsCsv&) = delete;
  StatsCsv& operator=(const StatsCsv&) = delete;
  StatsCsv& operator=(StatsCsv&&) = delete;
  ~StatsCsv();
  void row(std::int64_t step, int frame, double time, const WorldStepStats& s);
  Result<void> close();

 private:
  StatsCsv(std::FILE* f, std::string path) : file_(f), path_(std::move(path)) {}
  std::FILE* file_ = nullptr;
  std::string path_;
};

}  // namespace cleave::run
