// cleave-run's regression-trace format (demos/run/trace.h) read from memory: the golden traces read and
// write back byte for byte; every truncation, every broken header line and a record out of order is
// refused with a message naming the trace and the line or record; the fuzz seeds are valid traces;
// and every crash file the trace fuzzer ever found (tests/data/fuzz_regressions/trace/) replays
// through the fuzz target's own function, with floating-point traps on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "../fuzz/fuzz_trace_target.h"
#include "trace.h"

namespace cleave::run {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<fs::path> goldenTraces() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(CLEAVE_REGRESSION_DIR))
    if (e.path().extension() == ".trace") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// Two bodies and a rigid body, 2 frames × 2 substeps, full positions every 2 steps (steps 0, 2, 4).
Trace smallTrace() {
  Trace t;
  t.header.scene = "small scene";
  t.header.stepSize = 1.0 / 120;
  t.header.frames = 2;
  t.header.substeps = 2;
  t.header.positionsEvery = 2;
  t.header.positionTolerance = 1e-6;
  t.header.rotationTolerance = 2e-6;
  t.header.bodies = {{3, "bar"}, {2, "ball body"}};
  t.header.rigids = {"ground"};
  for (std::int64_t k = 0; k < t.header.records(); ++k) {
    TraceState s;
    s.step = k;
    for (const auto& [particles, name] : t.header.bodies) {
      TraceState::BodyState b;
      b.topology = 0x1234567890abcdefull + std::uint64_t(k);
      b.groups = 1;
      b.clusters = 4;
      b.centre = Vec3(0.5, double(k), -1);
      b.lo = Vec3(-1, -2, -3);
      b.hi = Vec3(1, 2, 3);
      if (t.header.fullRecord(k))
        for (int i = 0; i < 3 * particles; ++i) b.positions.push_back(float(i) * 0.25f + float(k));
      s.bodies.push_back(b);
    }
    s.rigids.emplace_back(Vec3(0, -0.5, 0), Quat(1, 0, 0, 0));
    t.states.push_back(s);
  }
  return t;
}

std::string text(const std::vector<std::uint8_t>& b) { return {b.begin(), b.end()}; }
std::vector<std::uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

TEST(Trace, GoldenTracesReadAndWriteBackByteForByte) {
  const auto files = goldenTraces();
  ASSERT_GE(files.size(), 5u) << CLEAVE_REGRESSION_DIR;
  for (const fs::path& f : files) {
    const std::vector<std::uint8_t> file = readBytes(f);
    const auto t = parseTrace(file, f.filename().string());
    ASSERT_TRUE(t.ok()) << t.error();
    EXPECT_EQ(std::int64_t(t->states.size()), t->header.records()) << f;
    EXPECT_GE(t->header.bodies.size(), 1u) << f;
    EXPECT_EQ(fuzz::serialiseTrace(t.value()), file) << f << ": the writer does not reproduce the file";
    // The file reader gives the same header and first record.
    auto r = TraceReader::open(f.string());
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_EQ(traceHeaderText(r.value()->header()), traceHeaderText(t->header));
    const auto first = r.value()->next();
    ASSERT_TRUE(first.ok()) << first.error();
    EXPECT_TRUE(compareStates(t->header, t->states[0], first.value(), 0, 0).empty());
    EXPECT_EQ(fuzz::traceOne(file.data(), file.size()), 0);
  }
}

TEST(Trace, WrittenTraceReadsBackEqual) {
  const Trace t = smallTrace();
  const std::vector<std::uint8_t> b = fuzz::serialiseTrace(t);
  const auto back = parseTrace(b, "t.trace");
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->header.scene, "small scene");
  EXPECT_EQ(back->header.stepSize, 1.0 / 120);
  EXPECT_EQ(back->header.bodies, t.header.bodies);
  EXPECT_EQ(back->header.rigids, t.header.rigids);
  EXPECT_EQ(back->header.positionTolerance, 1e-6);
  EXPECT_EQ(back->header.rotationTolerance, 2e-6);
  ASSERT_EQ(back->states.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_TRUE(compareStates(t.header, t.states[k], back->states[k], 0, 0).empty()) << "step " << k;
    EXPECT_EQ(back->states[k].bodies[0].positions, t.states[k].bodies[0].positions) << "step " << k;
    EXPECT_EQ(back->states[k].bodies[0].topology, t.states[k].bodies[0].topology) << "step " << k;
  }
  // Steps 0, 2 and the last (4) are full; 1 and 3 are summaries.
  EXPECT_EQ(back->states[1].bodies[0].positions.size(), 0u);
  EXPECT_EQ(back->states[4].bodies[1].positions.size(), 6u);
}

TEST(Trace, EveryTruncationAndAnyExtraByteIsRefused) {
  const std::vector<std::uint8_t> b = fuzz::serialiseTrace(smallTrace());
  for (std::size_t n = 0; n < b.size(); ++n) {
    const auto r = parseTrace(std::span(b.data(), n), "t.trace");
    ASSERT_FALSE(r.ok()) << "prefix of " << n << " of " << b.size() << " bytes accepted";
    ASSERT_EQ(r.error().rfind("t.trace:", 0), 0u) << r.error();
  }
  std::vector<std::uint8_t> longer = b;
  longer.push_back(0);
  const auto r = parseTrace(longer, "t.trace");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("does not match its header"), std::string::npos) << r.error();
}

// Replaces the first occurrence of `from` in the header text; the result must be refused with `message`.
struct Broken {
  const char* from;
  const char* to;
  const char* message;
};

TEST(Trace, BrokenHeaderLinesAreRefusedByName) {
  const std::vector<std::uint8_t> good = fuzz::serialiseTrace(smallTrace());
  const std::string s = text(good);
  const std::string longLine = "scene " + std::string(5000, 'x');
  const Broken cases[] = {
      {"cleave-trace 1", "cleave-trace 2", "t.trace:1: not a cleave trace"},
      {"step_size 0.0083333333333333332", "step_size 0", "t.trace:3: expected \"step_size <s>\" with s in (0, 1]"},
      {"step_size 0.0083333333333333332", "step_size nan", "t.trace:3: expected \"step_size"},
      {"step_size 0.0083333333333333332", "step_size 2", "t.trace:3: expected \"step_size"},
      {"frames 2 substeps 2", "frames 100000 substeps 100000", "t.trace:4: expected \"frames F substeps S\""},
      {"frames 2 substeps 2", "frames 2 substeps 0", "t.trace:4: expected \"frames F substeps S\""},
      {"frames 2 substeps 2", "frames 2 substeps 2 3", "t.trace:4: expected \"frames F substeps S\""},
      {"frames 2 substeps 2", "frames 99999999999 substeps 2", "t.trace:4: expected \"frames"},
      {"positions_every 2", "positions_every 0", "t.trace:5: expected \"positions_every K\""},
      {"tolerance 9.9999999999999995e-07", "tolerance -1", "t.trace:6: expected \"tolerance <m> <rad>\""},
      {"bodies 2", "bodies 100001", "t.trace:7: expected \"bodies B\" with B in 0..100000"},
      {"bodies 2", "bodies 3", "t.trace:10: expected \"body <particles> <name>\""},
      {"body 3 bar", "body 100000001 bar", "t.trace:8: expected \"body <particles> <name>\" with at most 1e8"},
      {"body 3 bar", "body -1 bar", "t.trace:8: expected \"body"},
      {"body 3 bar", "body 4 bar", "does not match its header"},
      {"body 3 bar", "body 100000000 bar", "does not match its header"},
      {"rigids 1", "rigids 2", "t.trace:12: expected \"rigid <name>\""},
      {"rigid ground", "rigi ground", "t.trace:11: expected \"rigid <name>\""},
      {"scene small scene", "scene a\nscene b", "t.trace:3: header line \"scene\" given twice"},
      {"scene small scene", "colour red", "t.trace:2: unknown header line \"colour red\""},
      {"scene small scene", longLine.c_str(), "t.trace:2: header ends before end_header"},
      {"end_header\n", "end_header", "t.trace:12: "},
      {"bodies 2\nbody 3 bar\nbody 2 ball body\n", "", "t.trace:9: header lacks one of step_size, frames, bodies, rigids"}
  };
  for (const Broken& c : cases) {
    std::string t = s;
    const std::size_t at = t.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from << " not in\n" << s.substr(0, 200);
    t.replace(at, std::string(c.from).size(), c.to);
    const auto r = parseTrace(bytes(t), "t.trace");
    ASSERT_FALSE(r.ok()) << "accepted with \"" << c.from << "\" -> \"" << c.to << "\"";
    EXPECT_NE(r.error().find(c.message), std::string::npos) << "got: " << r.error() << "\nwanted: " << c.message;
  }
}

TEST(Trace, RecordOutOfOrderIsRefused) {
  Trace t = smallTrace();
  std::vector<std::uint8_t> b = fuzz::serialiseTrace(t);
  // The second record starts recordBytes(full) after the header; its first 8 bytes are its step.
  const std::size_t second = traceHeaderText(t.header).size() + t.header.recordBytes(true);
  const std::int64_t wrong = 5;
  std::memcpy(b.data() + second, &wrong, sizeof wrong);
  const auto r = parseTrace(b, "t.trace");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error(), "t.trace: record 1 holds step 5");
  // A reader stops after the last record.
  auto reader = TraceReader::fromBytes(fuzz::serialiseTrace(t), "t.trace");
  ASSERT_TRUE(reader.ok());
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(reader.value()->next().ok());
  EXPECT_FALSE(reader.value()->next().ok());
}

TEST(Trace, WriterRefusesAStateThatDoesNotFitTheHeader) {
  const Trace t = smallTrace();
  std::vector<std::uint8_t> out;
  TraceState s = t.states[0];
  s.bodies[0].positions.pop_back();
  EXPECT_FALSE(appendTraceRecord(t.header, s, out).ok());
  s = t.states[1];
  s.rigids.clear();
  EXPECT_FALSE(appendTraceRecord(t.header, s, out).ok());
  EXPECT_TRUE(appendTraceRecord(t.header, t.states[1], out).ok());
  EXPECT_EQ(out.size(), t.header.recordBytes(false));
}

TEST(Trace, MissingFileIsAnError) {
  const auto r = TraceReader::open("/nonexistent-cleave/none.trace");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().rfind("/nonexistent-cleave/none.trace: cannot open the trace", 0), 0u) << r.error();
}

// The fuzzer starts from these: they must be accepted, or it would only ever test the rejection paths.
TEST(Trace, FuzzSeedsAreValidTraces) {
  for (const fs::path& f : goldenTraces()) {
    const std::vector<std::uint8_t> file = readBytes(f);
    const auto seeds = fuzz::traceSeeds(parseTrace(file).value());
    ASSERT_EQ(seeds.size(), 2u);
    for (const auto& seed : seeds) {
      EXPECT_LT(seed.size(), 65536u) << f << ": over the fuzzer's -max_len";
      EXPECT_TRUE(parseTrace(seed).ok()) << f;
      EXPECT_EQ(fuzz::traceOne(seed.data(), seed.size()), 0);
    }
  }
}

// --- compareStates on states that differ ----------------------------------------------------------

// The first state that compareStates finds beyond tolerance, and its message, as cleave-run's
// regression check walks a trace (demos/run/main.cpp stops at the first difference).
std::pair<std::int64_t, std::string> firstDifference(const Trace& expected, const Trace& actual, double pos, double rot) {
  for (std::size_t k = 0; k < expected.states.size(); ++k)
    if (std::string d = compareStates(expected.header, expected.states[k], actual.states[k], pos, rot); !d.empty())
      return {expected.states[k].step, d};
  return {-1, {}};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Each compared quantity, moved by half the tolerance (passes) and by twice it (fails, naming the step
// and the quantity); a tolerance made 1000 times looser, or a quantity left out, fails here.
TEST(TraceCompare, ReportsTheStepAndQuantityBeyondToleranceAndNothingWithin) {
  const double posTol = 1e-3, rotTol = 2e-3;
  struct Case {
    const char* quantity;  // expected in the message
    std::function<void(TraceState&, double)> move;  // moves the quantity by `by` (m or rad)
    double tolerance;
  };
  const Case cases[] = {
      {"body 1 (ball body) centre of mass differs by", [](TraceState& s, double by) { s.bodies[1].centre.y() += by; }, posTol},
      {"body 0 (bar) bounds min differs by", [](TraceState& s, double by) { s.bodies[0].lo.x() -= by; }, posTol},
      {"body 1 (ball body) bounds max differs by", [](TraceState& s, double by) { s.bodies[1].hi.z() += by; }, posTol},
      {"body 0 (bar) particle 2 position differs by",
       [](TraceState& s, double by) { if (!s.bodies[0].positions.empty()) s.bodies[0].positions[7] += float(by); }, posTol},
      {"rigid body 0 (ground) position differs by", [](TraceState& s, double by) { s.rigids[0].first.x() += by; }, posTol},
      {"rigid body 0 (ground) rotation differs by",
       [](TraceState& s, double by) { s.rigids[0].second = Quat(Eigen::AngleAxisd(by, Vec3::UnitY())); }, rotTol},
  };
  const Trace expected = smallTrace();
  for (const Case& c : cases) {
    for (const std::int64_t at : {std::int64_t(2), std::int64_t(4)}) {  // full records (positions present)
      Trace within = expected, beyond = expected;
      for (std::size_t k = std::size_t(at); k < expected.states.size(); ++k) {  // from `at` on, as a drift would
        c.move(within.states[k], 0.5 * c.tolerance);
        c.move(beyond.states[k], 2.0 * c.tolerance);
      }
      EXPECT_EQ(firstDifference(expected, within, posTol, rotTol).first, -1)
          << c.quantity << ": half the tolerance reported: " << firstDifference(expected, within, posTol, rotTol).second;
      const auto [step, message] = firstDifference(expected, beyond, posTol, rotTol);
      EXPECT_EQ(step, at) << c.quantity << ": " << message;
      EXPECT_EQ(message.rfind("step " + std::to_string(at) + " (t = ", 0), 0u) << message;
      EXPECT_TRUE(contains(message, c.quantity)) << "wanted \"" << c.quantity << "\" in: " << message;
      EXPECT_TRUE(contains(message, c.tolerance == rotTol ? "(tolerance 0.002 rad)" : "(tolerance 0.001 m)"))
          << message;
      // Zero tolerance reports even the half step; a tolerance above the change reports nothing.
      EXPECT_EQ(firstDifference(expected, within, 0, 0).first, at) << c.quantity;
      EXPECT_EQ(firstDifference(expected, beyond, 3 * posTol, 3 * rotTol).first, -1) << c.quantity;
    }
  }
}

// Counts are compared exactly, whatever the tolerance: clusters (fracture), groups and topology.
TEST(TraceCompare, CountsAndTopologyDifferAtAnyTolerance) {
  const Trace expected = smallTrace();
  Trace a = expected;
  a.states[3].bodies[1].clusters = 5;
  auto [step, message] = firstDifference(expected, a, 1e9, 1e9);
  EXPECT_EQ(step, 3);
  EXPECT_TRUE(contains(message, "body 1 (ball body) has 5 clusters, the trace 4 (fracture differs)")) << message;
  a = expected;
  a.states[1].bodies[0].groups = 2;
  std::tie(step, message) = firstDifference(expected, a, 1e9, 1e9);
  EXPECT_EQ(step, 1);
  EXPECT_TRUE(contains(message, "body 0 (bar) fragment topology differs: 2 particle groups, the trace 1")) << message;
  a = expected;
  a.states[2].bodies[0].topology ^= 1;
  std::tie(step, message) = firstDifference(expected, a, 1e9, 1e9);
  EXPECT_EQ(step, 2);
  EXPECT_TRUE(contains(message, "(same count, different membership)")) << message;
  // Two differences: the earlier step is reported, and within a step the earlier body.
  a = expected;
  a.states[4].bodies[0].centre.x() += 1;
  a.states[3].bodies[1].centre.x() += 1;
  a.states[3].bodies[0].hi.x() += 1;
  std::tie(step, message) = firstDifference(expected, a, 1e-3, 1e-3);
  EXPECT_EQ(step, 3);
  EXPECT_TRUE(contains(message, "body 0 (bar) bounds max")) << message;
  EXPECT_TRUE(compareStates(expected.header, expected.states[3], expected.states[3], 0, 0).empty());
}

// --- Crash files found by the trace fuzzer, one test each --------------------------------------------

class Replay : public ::testing::Test {
 public:
  explicit Replay(fs::path file) : file_(std::move(file)) {}
  void TestBody() override {
    const std::vector<std::uint8_t> b = readBytes(file_);
    EXPECT_EQ(fuzz::traceOne(b.data(), b.size()), 0) << file_;
  }

 private:
  fs::path file_;
};

int registerReplays() {
  const fs::path dir = fs::path(CLEAVE_TEST_DATA) / "fuzz_regressions" / "trace";
  if (!fs::is_directory(dir)) return 0;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "README.md") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    std::string name = f.filename().string();
    std::replace_if(name.begin(), name.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
    ::testing::RegisterTest("FuzzRegression_trace", name.c_str(), nullptr, f.string().c_str(), __FILE__, __LINE__,
                            [f]() -> ::testing::Test* { return new Replay(f); });
  }
  return int(files.size());
}

const int kReplays = registerReplays();

// The folder holds at least the trace fuzzer's seeds (two per golden trace, written by
// fuzz_make_trace_seeds), so the replays above are never an empty list: each seed is a trace the
// reader accepts, and any other file there (a crash) is one it accepts or refuses without breaking a
// promise of traceOne.
TEST(Trace, FuzzRegressionFolderHoldsTheSeeds) {
  const fs::path dir = fs::path(CLEAVE_TEST_DATA) / "fuzz_regressions" / "trace";
  ASSERT_TRUE(fs::is_directory(dir));
  const auto golden = goldenTraces();
  EXPECT_GE(kReplays, 2 * int(golden.size()));
  EXPECT_GT(kReplays, 0);
  for (const fs::path& g : golden)
    for (int k = 0; k < 2; ++k) {
      const fs::path seed = dir / (g.stem().string() + "-" + std::to_string(k) + ".trace");
      ASSERT_TRUE(fs::is_regular_file(seed)) << seed << ": run fuzz_make_trace_seeds " << dir << " tests/regression/*.trace";
      const std::vector<std::uint8_t> b = readBytes(seed);
      const auto t = parseTrace(b, seed.filename().string());
      ASSERT_TRUE(t.ok()) << t.error();
      EXPECT_EQ(compareHeaders(t->header, t->header), "");
      EXPECT_EQ(t->header.frames, 3) << seed;
    }
}

}  // namespace
}  // namespace cleave::run
