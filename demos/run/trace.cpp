#include "trace.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <string_view>

namespace cleave::run {

static_assert(std::endian::native == std::endian::little, "traces are written in the host's (little-endian) order");

namespace {

template <class T>
void put(std::vector<std::uint8_t>& out, const T& v) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
  out.insert(out.end(), p, p + sizeof v);
}

// Callers check the record's size first: `take` never reads past it.
template <class T>
T take(const std::uint8_t*& p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  p += sizeof v;
  return v;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

std::string vecText(const Vec3& v) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.9g, %.9g, %.9g)", v.x(), v.y(), v.z());
  return b;
}

// A header line for messages: printable characters only, at most 60.
std::string shown(std::string_view line) {
  std::string r = "\"";
  for (char c : line.substr(0, 60)) r += (c >= 32 && c < 127) ? c : '?';
  return r + (line.size() > 60 ? "...\"" : "\"");
}

// Nothing but spaces left on a header line.
bool atEnd(std::istringstream& in) {
  in >> std::ws;
  return in.eof();
}

}  // namespace

std::size_t TraceHeader::recordBytes(bool full) const {
  std::size_t n = sizeof(std::int64_t);
  for (const auto& [particles, name] : bodies) {
    n += 8 + 4 + 4 + 9 * 8;
    if (full) n += std::size_t(particles) * 3 * sizeof(float);
  }
  return n + rigids.size() * 7 * 8;
}

std::uint64_t TraceHeader::recordsBytes() const {
  // records ≤ 1e9 and a record ≤ 1e5 bodies × 1.2e9 B: the total can exceed 64 bits, so count in long
  // double and saturate (a saturated size never matches a buffer).
  const std::int64_t n = records();
  const std::int64_t fulls = (n - 1) / positionsEvery + 1 + ((n - 1) % positionsEvery != 0 ? 1 : 0);
  const long double total =
      (long double)fulls * (long double)recordBytes(true) + (long double)(n - fulls) * (long double)recordBytes(false);
  return total >= 1.8e19L ? UINT64_MAX : std::uint64_t(total);
}

std::string traceHeaderText(const TraceHeader& h) {
  std::ostringstream s;
  s.precision(17);
  s << "cleave-trace 1\nscene " << h.scene << "\nstep_size " << h.stepSize << "\nframes " << h.frames << " substeps "
    << h.substeps << "\npositions_every " << h.positionsEvery << "\ntolerance " << h.positionTolerance << ' '
    << h.rotationTolerance << "\nbodies " << h.bodies.size() << '\n';
  for (const auto& [n, name] : h.bodies) s << "body " << n << ' ' << name << '\n';
  s << "rigids " << h.rigids.size() << '\n';
  for (const std::string& name : h.rigids) s << "rigid " << name << '\n';
  s << "end_header\n";
  return s.str();
}

Result<void> appendTraceRecord(const TraceHeader& h, const TraceState& s, std::vector<std::uint8_t>& out, bool last) {
  const bool full = h.fullRecord(s.step) || last;
  if (s.bodies.size() != h.bodies.size() || s.rigids.size() != h.rigids.size())
    return Error{"record of step " + std::to_string(s.step) + " does not fit the header (body or rigid count)"};
  for (std::size_t b = 0; b < s.bodies.size(); ++b)
    if (s.bodies[b].positions.size() != (full ? std::size_t(h.bodies[b].first) * 3 : 0))
      return Error{"record of step " + std::to_string(s.step) + ": body " + std::to_string(b) + " has " +
                   std::to_string(s.bodies[b].positions.size()) + " position values, the header's layout " +
                   std::to_string(full ? std::size_t(h.bodies[b].first) * 3 : 0)};
  const std::size_t start = out.size();
  put(out, s.step);
  for (const TraceState::BodyState& b : s.bodies) {
    put(out, b.topology);
    put(out, b.groups);
    put(out, b.clusters);
    for (const Vec3* v : {&b.centre, &b.lo, &b.hi})
      for (int k = 0; k < 3; ++k) put(out, (*v)[k]);
    for (float x : b.positions) put(out, x);
  }
  for (const auto& [p, q] : s.rigids) {
    for (int k = 0; k < 3; ++k) put(out, p[k]);
    for (double c : {q.x(), q.y(), q.z(), q.w()}) put(out, c);
  }
  if (out.size() - start != h.recordBytes(full)) return Error{"internal error: record size does not match the header"};
  return {};
}

// --- Writer ---------------------------------------------------------------------------------------

Result<std::unique_ptr<TraceWriter>> TraceWriter::create(const std::string& path, const TraceHeader& h) {
  std::unique_ptr<TraceWriter> w(new TraceWriter());
  w->path_ = path;
  w->header_ = h;
  w->file_ = std::fopen(path.c_str(), "wb");
  if (!w->file_) return Error{path + ": cannot create the trace"};
  const std::string text = traceHeaderText(h);
  if (std::fwrite(text.data(), 1, text.size(), w->file_) != text.size()) return Error{path + ": write failed"};
  return w;
}

TraceWriter::~TraceWriter() {
  if (file_) std::fclose(file_);
}

Result<void> TraceWriter::write(const TraceState& s, bool last) {
  std::vector<std::uint8_t> out;
  if (auto r = appendTraceRecord(header_, s, out, last); !r) return Error{path_ + ": " + r.error()};
  if (std::fwrite(out.data(), 1, out.size(), file_) != out.size()) return Error{path_ + ": write failed"};
  ++written_;
  return {};
}

Result<void> TraceWriter::close() {
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) return Error{path_ + ": write failed"};
  if (written_ != header_.records())
    return Error{path_ + ": run ended after " + std::to_string(written_) + " of " + std::to_string(header_.records()) +
                 " records"};
  return {};
}

Result<void> TraceWriter::closeAfter(int frames) {
  if (frames < 1 || frames > header_.frames) return Error{path_ + ": cannot end the trace after " + std::to_string(frames) + " frames"};
  const std::string before = traceHeaderText(header_);
  TraceHeader shorter = header_;
  shorter.frames = frames;
  std::string text = traceHeaderText(shorter);
  // Fewer frames never takes more digits; spaces at the end of the line keep every record where it is.
  const std::size_t lineEnd = text.find('\n', text.find("\nframes ") + 1);
  text.insert(lineEnd, before.size() - text.size(), ' ');
  if (std::fflush(file_) != 0 || std::fseek(file_, 0, SEEK_SET) != 0 ||
      std::fwrite(text.data(), 1, text.size(), file_) != text.size()) {
    std::fclose(file_);
    file_ = nullptr;
    return Error{path_ + ": write failed"};
  }
  header_ = shorter;
  return close();
}

// --- Reader ---------------------------------------------------------------------------------------

Result<std::unique_ptr<TraceReader>> TraceReader::open(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return Error{path + ": cannot open the trace: " + ec.message()};
  if (size > kMaxTraceBytes)
    return Error{path + ": " + std::to_string(size) + " bytes: traces over 4 GiB are refused (read into memory)"};
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return Error{path + ": cannot open the trace"};
  std::vector<std::uint8_t> bytes(size);
  const std::size_t got = size ? std::fread(bytes.data(), 1, bytes.size(), f) : 0;
  const bool extra = std::fgetc(f) != EOF;
  std::fclose(f);
  if (got != bytes.size() || extra) return Error{path + ": the file changed while it was read"};
  return fromBytes(std::move(bytes), path);
}

Result<std::unique_ptr<TraceReader>> TraceReader::fromBytes(std::vector<std::uint8_t> bytes, const std::string& name) {
  std::unique_ptr<TraceReader> r(new TraceReader());
  r->name_ = name;
  r->bytes_ = std::move(bytes);
  TraceHeader& h = r->header_;
  const std::string_view all(reinterpret_cast<const char*>(r->bytes_.data()), r->bytes_.size());
  std::size_t at = 0;
  int lineNo = 0;
  std::string line;
  auto bad = [&](const std::string& what) { return Error{name + ":" + std::to_string(lineNo) + ": " + what}; };
  // The next line without its newline; false at the end of the bytes or when a line is too long.
  auto next = [&]() {
    ++lineNo;
    const std::size_t end = all.find('\n', at);
    if (end == std::string_view::npos || end - at > std::size_t(kMaxTraceHeaderLine)) return false;
    line.assign(all.substr(at, end - at));
    at = end + 1;
    return true;
  };
  if (!next() || line != "cleave-trace 1") return bad("not a cleave trace (expected \"cleave-trace 1\")");
  bool sawScene = false, sawBodies = false, sawRigids = false, sawFrames = false, sawStep = false, sawEvery = false,
       sawTolerance = false;
  auto once = [&](bool& seen) {
    const bool first = !seen;
    seen = true;
    return first;
  };
  while (true) {
    if (!next()) return bad("header ends before end_header (or a line is over 4096 bytes)");
    if (line == "end_header") break;
    std::istringstream in(line);
    std::string key;
    in >> key;
    const std::string dup = "header line \"" + key + "\" given twice";
    if (key == "scene") {
      if (!once(sawScene)) return bad(dup);
      std::getline(in >> std::ws, h.scene);
    } else if (key == "step_size") {
      if (!once(sawStep)) return bad(dup);
      if (!(in >> h.stepSize) || !(h.stepSize > 0 && h.stepSize <= 1) || !atEnd(in))
        return bad("expected \"step_size <s>\" with s in (0, 1]");
    } else if (key == "frames") {
      if (!once(sawFrames)) return bad(dup);
      std::string sub;
      if (!(in >> h.frames >> sub >> h.substeps) || sub != "substeps" || h.frames < 1 || h.substeps < 1 ||
          h.records() > kMaxTraceRecords || !atEnd(in))
        return bad("expected \"frames F substeps S\" with F, S >= 1 and at most 1e9 steps");
    } else if (key == "positions_every") {
      if (!once(sawEvery)) return bad(dup);
      if (!(in >> h.positionsEvery) || h.positionsEvery < 1 || !atEnd(in))
        return bad("expected \"positions_every K\" with K >= 1");
    } else if (key == "tolerance") {
      if (!once(sawTolerance)) return bad(dup);
      if (!(in >> h.positionTolerance >> h.rotationTolerance) || !(h.positionTolerance >= 0) ||
          !(h.rotationTolerance >= 0) || !atEnd(in))
        return bad("expected \"tolerance <m> <rad>\", both >= 0");
    } else if (key == "bodies") {
      if (!once(sawBodies)) return bad(dup);
      long long n = -1;
      if (!(in >> n) || n < 0 || n > kMaxTraceBodies || !atEnd(in)) return bad("expected \"bodies B\" with B in 0..100000");
      // One line per body: the list grows only as lines are actually there.
      for (long long b = 0; b < n; ++b) {
        if (!next()) return bad("header ends inside the body list (" + std::to_string(b) + " of " + std::to_string(n) + ")");
        std::istringstream bl(line);
        long long particles = -1;
        std::string bodyName;
        if (!(bl >> key >> particles) || key != "body" || particles < 0 || particles > kMaxTraceParticles)
          return bad("expected \"body <particles> <name>\" with at most 1e8 particles, got " + shown(line));
        std::getline(bl >> std::ws, bodyName);
        h.bodies.emplace_back(int(particles), bodyName);
      }
    } else if (key == "rigids") {
      if (!once(sawRigids)) return bad(dup);
      long long n = -1;
      if (!(in >> n) || n < 0 || n > kMaxTraceRigids || !atEnd(in)) return bad("expected \"rigids R\" with R in 0..100000");
      for (long long k = 0; k < n; ++k) {
        if (!next()) return bad("header ends inside the rigid list (" + std::to_string(k) + " of " + std::to_string(n) + ")");
        std::istringstream rl(line);
        std::string rigidName;
        if (!(rl >> key) || key != "rigid") return bad("expected \"rigid <name>\", got " + shown(line));
        std::getline(rl >> std::ws, rigidName);
        h.rigids.push_back(rigidName);
      }
    } else {
      return bad("unknown header line " + shown(line));
    }
  }
  if (!sawBodies || !sawRigids || !sawFrames || !sawStep)
    return bad("header lacks one of step_size, frames, bodies, rigids");
  // The size the header implies, computed without overflow before any record is read.
  r->headerBytes_ = r->offset_ = at;
  const std::uint64_t records = h.recordsBytes();
  const std::uint64_t have = r->bytes_.size() - at;
  if (records != have)
    return Error{name + ": size " + std::to_string(r->bytes_.size()) + " bytes does not match its header (" +
                 (records == UINT64_MAX ? std::string("more than 2^64") : std::to_string(at + records)) +
                 " bytes expected): truncated or not written by cleave-run"};
  return r;
}

Result<TraceState> TraceReader::next() {
  if (next_ >= header_.records()) return Error{name_ + ": no more records (the trace holds " +
                                               std::to_string(header_.records()) + ")"};
  const bool full = header_.fullRecord(next_);
  const std::size_t size = header_.recordBytes(full);
  if (size > bytes_.size() - offset_) return Error{name_ + ": record " + std::to_string(next_) + " is truncated"};
  const std::uint8_t* p = bytes_.data() + offset_;
  TraceState s;
  s.step = take<std::int64_t>(p);
  if (s.step != next_) return Error{name_ + ": record " + std::to_string(next_) + " holds step " + std::to_string(s.step)};
  for (const auto& [particles, name] : header_.bodies) {
    TraceState::BodyState b;
    b.topology = take<std::uint64_t>(p);
    b.groups = take<std::int32_t>(p);
    b.clusters = take<std::int32_t>(p);
    for (Vec3* v : {&b.centre, &b.lo, &b.hi})
      for (int k = 0; k < 3; ++k) (*v)[k] = take<double>(p);
    if (full) {
      b.positions.resize(std::size_t(particles) * 3);
      if (!b.positions.empty()) std::memcpy(b.positions.data(), p, b.positions.size() * sizeof(float));
      p += b.positions.size() * sizeof(float);
    }
    s.bodies.push_back(std::move(b));
  }
  for (std::size_t r = 0; r < header_.rigids.size(); ++r) {
    Vec3 x;
    for (int k = 0; k < 3; ++k) x[k] = take<double>(p);
    double q[4];
    for (double& c : q) c = take<double>(p);
    s.rigids.emplace_back(x, Quat(q[3], q[0], q[1], q[2]));
  }
  offset_ += size;
  ++next_;
  return s;
}

Result<Trace> parseTrace(std::span<const std::uint8_t> bytes, const std::string& name) {
  auto r = TraceReader::fromBytes(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), name);
  if (!r) return Error{r.error()};
  TraceReader& reader = *r.value();
  Trace t;
  t.header = reader.header();
  t.states.reserve(std::size_t(t.header.records()));  // ≤ bytes / 8: the size check passed
  for (std::int64_t k = 0; k < t.header.records(); ++k) {
    auto s = reader.next();
    if (!s) return Error{s.error()};
    t.states.push_back(std::move(s).value());
  }
  return t;
}

// --- Comparison -----------------------------------------------------------------------------------

std::string compareHeaders(const TraceHeader& t, const TraceHeader& s) {
  if (t.stepSize != s.stepSize)
    return "step size differs: trace " + std::to_string(t.stepSize) + " s, scene " + std::to_string(s.stepSize) + " s";
  if (t.substeps != s.substeps)
    return "substeps differ: trace " + std::to_string(t.substeps) + ", scene " + std::to_string(s.substeps);
  if (t.bodies.size() != s.bodies.size())
    return "body count differs: trace " + std::to_string(t.bodies.size()) + ", scene " + std::to_string(s.bodies.size());
  for (std::size_t b = 0; b < t.bodies.size(); ++b)
    if (t.bodies[b].first != s.bodies[b].first)
      return "body " + std::to_string(b) + " (" + s.bodies[b].second + ") has " + std::to_string(s.bodies[b].first) +
             " particles, the trace " + std::to_string(t.bodies[b].first) + " (mesh or generator changed?)";
  if (t.rigids.size() != s.rigids.size())
    return "rigid body count differs: trace " + std::to_string(t.rigids.size()) + ", scene " + std::to_string(s.rigids.size());
  return {};
}

std::string compareStates(const TraceHeader& h, const TraceState& e, const TraceState& a, double posTol, double rotTol) {
  const std::string at = "step " + std::to_string(a.step) + " (t = " + fmt(double(a.step) * h.stepSize) + " s): ";
  for (std::size_t b = 0; b < e.bodies.size(); ++b) {
    const auto& eb = e.bodies[b];
    const auto& ab = a.bodies[b];
    const std::string who = "body " + std::to_string(b) + " (" + h.bodies[b].second + ") ";
    if (eb.clusters != ab.clusters)
      return at + who + "has " + std::to_string(ab.clusters) + " clusters, the trace " + std::to_string(eb.clusters) +
             " (fracture differs)";
    if (eb.groups != ab.groups || eb.topology != ab.topology)
      return at + who + "fragment topology differs: " + std::to_string(ab.groups) + " particle groups, the trace " +
             std::to_string(eb.groups) + (eb.groups == ab.groups ? " (same count, different membership)" : "");
    const std::pair<const char*, std::pair<Vec3, Vec3>> summary[] = {
        {"centre of mass", {eb.centre, ab.centre}}, {"bounds min", {eb.lo, ab.lo}}, {"bounds max", {eb.hi, ab.hi}}};
    for (const auto& [what, v] : summary) {
      const double d = (v.first - v.second).norm();
      if (!(d <= posTol))
        return at + who + what + " differs by " + fmt(d) + " m (tolerance " + fmt(posTol) + " m): " + vecText(v.second) +
               ", the trace " + vecText(v.first);
    }
    if (!eb.positions.empty() && eb.positions.size() == ab.positions.size()) {
      for (std::size_t i = 0; i < eb.positions.size(); i += 3) {
        const Vec3 pe(eb.positions[i], eb.positions[i + 1], eb.positions[i + 2]);
        const Vec3 pa(ab.positions[i], ab.positions[i + 1], ab.positions[i + 2]);
        const double d = (pe - pa).norm();
        if (!(d <= posTol))
          return at + who + "particle " + std::to_string(i / 3) + " position differs by " + fmt(d) + " m (tolerance " +
                 fmt(posTol) + " m): " + vecText(pa) + ", the trace " + vecText(pe);
      }
    }
  }
  for (std::size_t r = 0; r < e.rigids.size(); ++r) {
    const std::string who = "rigid body " + std::to_string(r) + " (" + h.rigids[r] + ") ";
    const double d = (e.rigids[r].first - a.rigids[r].first).norm();
    if (!(d <= posTol))
      return at + who + "position differs by " + fmt(d) + " m (tolerance " + fmt(posTol) + " m): " +
             vecText(a.rigids[r].first) + ", the trace " + vecText(e.rigids[r].first);
    const double dot = std::min(1.0, std::fabs(e.rigids[r].second.dot(a.rigids[r].second)));
    const double angle = 2 * std::acos(dot);
    if (!(angle <= rotTol))
      return at + who + "rotation differs by " + fmt(angle) + " rad (tolerance " + fmt(rotTol) + " rad)";
  }
  return {};
}

}  // namespace cleave::run
