// Collision regression traces: the state of a scene after every Bullet step, recorded once (--record)
// and compared on later runs (--check) with tolerances, reporting the first step and quantity that
// differs.
//
// File format (version 1): a text header, then fixed-size binary records (little-endian).
//
//   cleave-trace 1
//   scene <name>                      informational
//   step_size <s>                     %.17g; must match the scene
//   frames <F> substeps <S>           records = F·S + 1 (the initial state, then after each step)
//   positions_every <K>               full particle positions in records whose step % K == 0, and the last
//   tolerance <m> <rad>               default position (m) and rotation (rad) tolerances for --check
//   bodies <B>
//   body <particles> <name>           B lines
//   rigids <R>
//   rigid <name>                      R lines
//   end_header
//
//   record: int64 step
//           per body:  uint64 topology hash (FNV-1a of the canonical particle-group labels),
//                      int32 particle groups, int32 clusters,
//                      float64 centre of mass[3], aabb min[3], aabb max[3],
//                      float32 positions[3·particles]   (only in full records)
//           per rigid: float64 position[3], float64 rotation quaternion (x, y, z, w)
//
// Every step carries the cheap summary (centre of mass, bounds, topology, rigid poses) so the first
// differing step is found exactly; full positions every K steps keep golden traces small.
//
// Reading works on bytes in memory (parseTrace, TraceReader::fromBytes; TraceReader::open reads the
// file first). The reader bounds every count and checks the total size the header implies against the
// bytes it has before allocating anything for a record, so a truncated or hostile trace gives a
// message naming the trace and the line or record, never a crash (fuzzed: tests/fuzz/fuzz_trace.cpp).
// Capturing a trace from a running world is in trace_capture.h (it needs Bullet; this file does not).
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cleave/result.h"
#include "cleave/types.h"

namespace cleave::run {

// Bounds the reader enforces (before allocating): a trace is read into memory whole.
constexpr std::size_t kMaxTraceBytes = std::size_t(1) << 32;  // 4 GiB
constexpr int kMaxTraceHeaderLine = 4096;                     // bytes, without the newline
constexpr int kMaxTraceBodies = 100000, kMaxTraceRigids = 100000;
constexpr int kMaxTraceParticles = 100'000'000;  // per body
constexpr std::int64_t kMaxTraceRecords = 1'000'000'000;

struct TraceHeader {
  std::string scene;
  double stepSize = 0;
  int frames = 0, substeps = 1;
  int positionsEvery = 1;
  double positionTolerance = 1e-5, rotationTolerance = 1e-5;
  std::vector<std::pair<int, std::string>> bodies;  // particles, name
  std::vector<std::string> rigids;

  std::int64_t records() const { return std::int64_t(frames) * substeps + 1; }
  bool fullRecord(std::int64_t step) const { return step % positionsEvery == 0 || step == records() - 1; }
  std::size_t recordBytes(bool full) const;
  // Bytes of all records together (header text not included); exact, as the counts are bounded.
  std::uint64_t recordsBytes() const;
};

// The state of one step as stored in a record.
struct TraceState {
  std::int64_t step = 0;
  struct BodyState {
    std::uint64_t topology = 0;
    std::int32_t groups = 0, clusters = 0;
    Vec3 centre = Vec3::Zero(), lo = Vec3::Zero(), hi = Vec3::Zero();
    std::vector<float> positions;  // empty in summary-only records
  };
  std::vector<BodyState> bodies;
  std::vector<std::pair<Vec3, Quat>> rigids;
};

// The text header, "cleave-trace 1" through "end_header\n", as TraceWriter writes it.
std::string traceHeaderText(const TraceHeader& header);
// Appends the record of `state` in the layout `header` gives it (`last`: the last record of a run stopped
// early, full as a last record is); fails if the state does not fit the header (body or rigid count, or a
// full record without 3·particles positions).
Result<void> appendTraceRecord(const TraceHeader& header, const TraceState& state, std::vector<std::uint8_t>& out,
                               bool last = false);

class TraceWriter {
 public:
  static Result<std::unique_ptr<TraceWriter>> create(const std::string& path, const TraceHeader& header);
  ~TraceWriter();
  Result<void> write(const TraceState& state, bool last = false);  // last: see appendTraceRecord
  Result<void> close();  // checks that every record was written
  // Ends a run stopped early after `frames` whole frames: rewrites the header's frame count in place
  // (padded to its old length) so the shorter trace is valid; checks that exactly its records were written.
  Result<void> closeAfter(int frames);
  const TraceHeader& header() const { return header_; }

 private:
  TraceWriter() = default;
  std::string path_;
  std::FILE* file_ = nullptr;
  TraceHeader header_;
  std::int64_t written_ = 0;
};

class TraceReader {
 public:
  // Reads the file (at most kMaxTraceBytes) and then as fromBytes, with the path in the messages.
  static Result<std::unique_ptr<TraceReader>> open(const std::string& path);
  // Validates the header and that the size matches it exactly; `name` prefixes every message.
  static Result<std::unique_ptr<TraceReader>> fromBytes(std::vector<std::uint8_t> bytes, const std::string& name);
  const TraceHeader& header() const { return header_; }
  std::size_t headerBytes() const { return headerBytes_; }
  // The record of the next step (records are read in order); fails after the last.
  Result<TraceState> next();

 private:
  TraceReader() = default;
  std::string name_;
  std::vector<std::uint8_t> bytes_;
  std::size_t headerBytes_ = 0, offset_ = 0;
  TraceHeader header_;
  std::int64_t next_ = 0;
};

// A whole trace decoded from memory: the header and every record, each checked (step numbers in
// order, full records where the header says).
struct Trace {
  TraceHeader header;
  std::vector<TraceState> states;
};
Result<Trace> parseTrace(std::span<const std::uint8_t> bytes, const std::string& name = "trace");

// Empty when the trace can check this scene; else what differs (step size, bodies, particle counts...).
std::string compareHeaders(const TraceHeader& trace, const TraceHeader& scene);

// Empty when `actual` matches `expected` within the tolerances; else the first difference, e.g.
// "step 12: body 0 (dumbbell) particle 1234 position differs by 3.2e-03 m (tolerance 1e-05 m)".
std::string compareStates(const TraceHeader& header, const TraceState& expected, const TraceState& actual,
                          double positionTolerance, double rotationTolerance);

}  // namespace cleave::run
