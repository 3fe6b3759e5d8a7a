// The trace-file reader (demos/run/trace.h) as a fuzz target, shared by the libFuzzer harness
// (tests/fuzz/fuzz_trace.cpp), the seed maker (make_trace_seeds.cpp) and the GoogleTest that replays
// committed crash files (tests/demos/test_trace.cpp). Kept apart from fuzz_targets.h, which is core-only.
//
// Promises checked on every accepted input: one state per record, in step order, with the header's
// body and rigid counts and 3·particles positions exactly in full records; and the writer writes the
// records back byte for byte, its header text parses to the same header again.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>
#include <string>
#include <vector>

#include "trace.h"

namespace cleave::fuzz {

inline void requireTrace(bool condition, const char* what) {
  if (!condition) {
    std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
    std::abort();
  }
}

// Header text, then every record, as TraceWriter writes them.
inline std::vector<std::uint8_t> serialiseTrace(const run::Trace& t) {
  const std::string text = run::traceHeaderText(t.header);
  std::vector<std::uint8_t> out(text.begin(), text.end());
  for (const run::TraceState& s : t.states) requireTrace(run::appendTraceRecord(t.header, s, out).ok(), "appendTraceRecord refused a parsed record");
  return out;
}

inline int traceOne(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  const auto r = run::parseTrace(bytes, "fuzz.trace");
  if (!r) {
    requireTrace(r.error().rfind("fuzz.trace:", 0) == 0, "a rejection does not name the trace");
    return 0;
  }
  const run::Trace& t = r.value();
  const run::TraceHeader& h = t.header;
  requireTrace(std::int64_t(t.states.size()) == h.records(), "state count differs from the header's records");
  for (std::size_t k = 0; k < t.states.size(); ++k) {
    const run::TraceState& s = t.states[k];
    requireTrace(s.step == std::int64_t(k), "states out of step order");
    requireTrace(s.bodies.size() == h.bodies.size() && s.rigids.size() == h.rigids.size(), "state does not fit the header");
    for (std::size_t b = 0; b < s.bodies.size(); ++b)
      requireTrace(s.bodies[b].positions.size() == (h.fullRecord(s.step) ? 3 * std::size_t(h.bodies[b].first) : 0),
                   "positions do not follow the header's layout");
  }
  // Round trip: the records are exactly the input's last bytes; the written header reads back the same.
  const std::vector<std::uint8_t> written = serialiseTrace(t);
  const std::uint64_t records = h.recordsBytes();
  requireTrace(records <= size && records <= written.size(), "record bytes exceed the input");
  requireTrace(std::equal(bytes.end() - std::ptrdiff_t(records), bytes.end(), written.end() - std::ptrdiff_t(records)),
               "records do not write back byte for byte");
  const auto again = run::parseTrace(written, "rewritten.trace");
  requireTrace(again.ok(), "the writer's output of an accepted trace is refused");
  requireTrace(run::traceHeaderText(again->header) == run::traceHeaderText(h), "header changes through write and read");
  requireTrace(run::compareHeaders(again->header, h).empty(), "rewritten header does not fit the original");
  return 0;
}

// Small valid traces for the corpus, derived from real ones (golden traces are 70–270 KB, over the
// fuzzer's 64 KB inputs): the same header lines, names and first records, with at most 8 particles
// per body and 3 frames of 2 substeps (full positions every 3 steps).
inline std::vector<std::vector<std::uint8_t>> traceSeeds(const run::Trace& real) {
  std::vector<std::vector<std::uint8_t>> seeds;
  for (int every : {1, 3}) {
    run::Trace t;
    t.header = real.header;
    t.header.frames = 3;
    t.header.substeps = 2;
    t.header.positionsEvery = every;
    for (auto& [particles, name] : t.header.bodies) particles = std::min(particles, 8);
    for (std::int64_t k = 0; k < t.header.records(); ++k) {
      run::TraceState s = real.states[std::size_t(std::min<std::int64_t>(k, std::int64_t(real.states.size()) - 1))];
      s.step = k;
      const run::TraceState& full = real.states.front();  // step 0 is always a full record
      for (std::size_t b = 0; b < s.bodies.size(); ++b) {
        s.bodies[b].positions.clear();
        if (t.header.fullRecord(k))
          s.bodies[b].positions.assign(full.bodies[b].positions.begin(),
                                       full.bodies[b].positions.begin() + 3 * std::ptrdiff_t(t.header.bodies[b].first));
      }
      t.states.push_back(std::move(s));
    }
    seeds.push_back(serialiseTrace(t));
  }
  return seeds;
}

}  // namespace cleave::fuzz
