#include "harness.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdarg>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numeric>
#include <pthread.h>
#include <sched.h>
#include <thread>

#include <LinearMath/btScalar.h>

namespace cleave::bench {

namespace {
// Nearest-rank percentile on sorted data (no interpolation, so a reported value was really measured).
double percentile(const std::vector<double>& sorted, double q) {
  const auto n = static_cast<double>(sorted.size());
  auto k = static_cast<size_t>(std::clamp(q * (n - 1) + 0.5, 0.0, n - 1));
  return sorted[k];
}

std::string cpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(line.find_first_not_of(' ', colon + 1));
    }
  return "unknown CPU";
}
}  // namespace

Summary summarize(std::vector<double> samples) {
  Summary s;
  if (samples.empty()) return s;
  std::sort(samples.begin(), samples.end());
  s.count = static_cast<int>(samples.size());
  s.median = percentile(samples, 0.5);
  s.p10 = percentile(samples, 0.1);
  s.p90 = percentile(samples, 0.9);
  s.max = samples.back();
  s.mean = std::accumulate(samples.begin(), samples.end(), 0.0) / static_cast<double>(samples.size());
  return s;
}

std::string machineLine() {
  char date[32] = "";
  const std::time_t t = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M", std::localtime(&t));
  const char* commit = std::getenv("CLEAVE_BENCH_COMMIT");
  return fmt("# machine: %s, %u cores, %s %s, flags \"%s\", Bullet 3.24 %s, commit %s, %s", cpuModel().c_str(),
             std::thread::hardware_concurrency(), CLEAVE_BENCH_COMPILER, __VERSION__, CLEAVE_BENCH_FLAGS,
             sizeof(btScalar) == 8 ? "double" : "float", commit ? commit : "unknown", date);
}

Csv::Csv(const std::string& path, const std::string& description, const std::string& header) {
  // The output folder (--out) is created if missing; a CSV that cannot be written stops the program
  // before it runs for minutes and writes nothing.
  std::error_code ec;
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) {
    std::fprintf(stderr, "bench: cannot write %s: %s\n", path.c_str(), std::strerror(errno));
    std::exit(2);
  }
  std::fprintf(file_, "%s\n", machineLine().c_str());
  if (!description.empty()) std::fprintf(file_, "# %s\n", description.c_str());
  std::fprintf(file_, "%s\n", header.c_str());
}

Csv::~Csv() {
  if (file_) std::fclose(file_);
}

void Csv::row(const std::string& line) {
  if (!file_) return;
  std::fprintf(file_, "%s\n", line.c_str());
  std::fflush(file_);  // a run cut short still leaves every finished row on disk
}

std::string fmt(const char* format, ...) {
  va_list args;
  va_start(args, format);
  va_list copy;
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, format, copy);
  va_end(copy);
  std::string out(static_cast<size_t>(std::max(n, 0)), '\0');
  std::vsnprintf(out.data(), out.size() + 1, format, args);
  va_end(args);
  return out;
}

void checkArgs(int argc, char** argv, const char* usage, std::initializer_list<ArgOption> options) {
  auto find = [&](const char* name) -> const ArgOption* {
    for (const ArgOption& o : options)
      if (std::strcmp(o.name, name) == 0) return &o;
    return nullptr;
  };
  const char* program = argc > 0 ? argv[0] : "bench";
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      std::printf("usage: %s [options]\n%s\n\noptions:\n", program, usage);
      for (const ArgOption& o : options)
        std::printf("  %s%s  %s\n", o.name, o.kind == ArgKind::Flag ? "" : o.kind == ArgKind::Int ? " N" : " VALUE",
                    o.help);
      std::printf("  --help  this text\n");
      std::exit(0);
    }
    const ArgOption* o = find(argv[i]);
    if (!o) {
      std::fprintf(stderr, "%s: unknown option '%s' (--help lists the options)\n", program, argv[i]);
      std::exit(2);
    }
    if (o->kind == ArgKind::Flag) continue;
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s: option %s needs a value\n", program, o->name);
      std::exit(2);
    }
    const char* value = argv[++i];
    if (o->kind == ArgKind::Int) {
      char* end = nullptr;
      errno = 0;
      const long n = std::strtol(value, &end, 10);
      if (errno != 0 || end == value || *end != '\0' || n < 0 || n > 1000000000L) {
        std::fprintf(stderr, "%s: option %s needs a whole number from 0 to 1e9, not '%s'\n", program, o->name, value);
        std::exit(2);
      }
    }
  }
}

std::string argString(int argc, char** argv, const char* name, const std::string& fallback) {
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], name) == 0) return argv[i + 1];
  return fallback;
}

int argInt(int argc, char** argv, const char* name, int fallback) {
  const std::string s = argString(argc, argv, name, "");
  return s.empty() ? fallback : std::atoi(s.c_str());
}

bool argFlag(int argc, char** argv, const char* name) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], name) == 0) return true;
  return false;
}

namespace {
// Pins the calling thread to `cpu` alone; false where that CPU is not allowed.
bool pinTo(int cpu) {
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  return pthread_setaffinity_np(pthread_self(), sizeof one, &one) == 0;
}
}  // namespace

int pinCallingThread() {
  cpu_set_t allowed;
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) return -1;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (!CPU_ISSET(cpu, &allowed)) continue;
    return pinTo(cpu) ? cpu : -1;
  }
  return -1;
}

double crossCpuRoundTripNs(int roundTrips) {
  constexpr int kRepeats = 5;
  struct alignas(64) Line {
    std::atomic<long> value{0};
  };
  const auto line = std::make_unique<Line>();
  std::atomic<int> partnerCpu{-2};  // -2: not yet pinned, -1: no other CPU
  // The caller stays on its CPU meanwhile (on the partner's, each spin would wait for the scheduler).
  cpu_set_t callerMask;
  const bool haveMask = pthread_getaffinity_np(pthread_self(), sizeof callerMask, &callerMask) == 0;
  const int self = sched_getcpu();
  pinTo(self);
  const long total = static_cast<long>(roundTrips) * kRepeats;
  std::thread partner([&] {
    int pinned = -1;
    for (int cpu = 0; cpu < CPU_SETSIZE && pinned < 0; ++cpu)
      if (cpu != self && pinTo(cpu)) pinned = cpu;
    partnerCpu.store(pinned);
    if (pinned < 0) return;
    for (long i = 0; i < total; ++i) {  // answers each odd value with the next even one
      while (line->value.load(std::memory_order_acquire) != 2 * i + 1) {
      }
      line->value.store(2 * i + 2, std::memory_order_release);
    }
  });
  while (partnerCpu.load() == -2) std::this_thread::yield();
  std::vector<double> ns;
  if (partnerCpu.load() >= 0) {
    long i = 0;
    for (int r = 0; r < kRepeats; ++r) {
      const double t0 = nowMs();
      for (int k = 0; k < roundTrips; ++k, ++i) {
        line->value.store(2 * i + 1, std::memory_order_release);
        while (line->value.load(std::memory_order_acquire) != 2 * i + 2) {
        }
      }
      ns.push_back((nowMs() - t0) * 1e6 / roundTrips);
    }
  }
  partner.join();
  if (haveMask) pthread_setaffinity_np(pthread_self(), sizeof callerMask, &callerMask);
  return ns.empty() ? -1 : summarize(ns).median;
}

long peakRssKiB() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6);
  return 0;
}

}  // namespace cleave::bench
