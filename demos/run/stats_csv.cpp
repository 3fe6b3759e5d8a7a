#include "stats_csv.h"

namespace cleave::run {

Result<StatsCsv> StatsCsv::open(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Error{path + ": cannot create"};
  std::fputs("step,frame,time_s,step_ms,bullet_ms,predict_ms,shape_matching_ms,fracture_detection_ms,splitting_ms,"
             "fracture_vertices_ms,surface_rebuild_ms,clusters,clusters_split,fragments,fracture_events,frozen_bodies,"
             "sleeping_bodies\n",
             f);
  return StatsCsv(f, path);
}

StatsCsv::~StatsCsv() {
  if (file_) std::fclose(file_);
}

void StatsCsv::row(std::int64_t step, int frame, double time, const WorldStepStats& s) {
  const StepStats& c = s.core;
  std::fprintf(file_, "%lld,%d,%.6f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%d,%d,%d,%d,%d,%d\n", static_cast<long long>(step),
               frame, time, s.stepMs, s.bulletMs, c.predictMs, c.shapeMatchingMs, c.fractureDetectionMs, c.splittingMs,
               c.fractureVerticesMs, c.surfaceRebuildMs, s.clusters, c.clustersSplit, s.fragments, s.fractureEvents, s.frozenBodies, s.sleepingBodies);
}

Result<void> StatsCsv::close() {
  std::FILE* f = file_;
  file_ = nullptr;
  if (!f || std::fclose(f) != 0) return Error{path_ + ": write failed"};
  return {};
}

}  // namespace cleave::run
