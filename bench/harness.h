// Bench harness: timing statistics (median, p10, p90), the machine description line every CSV starts
// with, and a tiny CSV writer. Benchmarks are programs; nothing here is a test.
#pragma once

#include <chrono>
#include <cstdio>
#include <initializer_list>
#include <string>
#include <vector>

namespace cleave::bench {

// Wall clock in milliseconds since an arbitrary origin (steady, so never goes backwards).
inline double nowMs() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Order statistics of a set of samples (ms). Empty input gives zeros.
struct Summary {
  double median = 0, p10 = 0, p90 = 0, mean = 0, max = 0;
  int count = 0;
};
Summary summarize(std::vector<double> samples);

// "# machine: <cpu model>, <n> cores, <compiler>, flags <...>, Bullet <float|double> 3.24, <date>"
std::string machineLine();

// Writes a CSV file: the machine line as a comment, an optional comment describing the file, the
// header row and then rows added one at a time (fields are joined with commas as given).
class Csv {
 public:
  Csv(const std::string& path, const std::string& description, const std::string& header);
  ~Csv();
  Csv(const Csv&) = delete;
  Csv& operator=(const Csv&) = delete;
  bool ok() const { return file_ != nullptr; }
  void row(const std::string& line);

 private:
  std::FILE* file_ = nullptr;
};

// printf-style formatting into a std::string (for CSV rows and log lines).
std::string fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));

// Command-line helpers shared by the bench programs: "--name value".
// One option a bench program accepts: a bare flag, a whole number or a text value, with a help line.
enum class ArgKind { Flag, Int, Text };
struct ArgOption {
  const char* name;  // "--frames"
  ArgKind kind;
  const char* help;  // "frames per scene (default 180)"
};
// Checks the whole command line before the program runs anything: --help (or -h) prints `usage` and
// the options and exits 0; an unknown option, a missing value or a value that is not a whole number
// where one is read exits with status 2 and a message naming it.
void checkArgs(int argc, char** argv, const char* usage, std::initializer_list<ArgOption> options);
std::string argString(int argc, char** argv, const char* name, const std::string& fallback);
int argInt(int argc, char** argv, const char* name, int fallback);
bool argFlag(int argc, char** argv, const char* name);

// Pins the calling thread to the first CPU it may run on and returns that CPU (-1 where it cannot).
// On this shared 2-vCPU VM an unpinned single-threaded run migrates between the CPUs and pays for the
// cold caches at random (1-ring 30 it shape matching: 4.3 ms pinned, 6.0 ms in unpinned runs); the
// bench programs pin their main thread after starting their thread pool (whose worker keeps the
// whole mask and runs on the other CPU), so the peers and cleave see the same conditions.
int pinCallingThread();

// Median round trip (ns) of one cache line between the calling thread's CPU and another CPU this
// process may use (a ping-pong of `roundTrips` hand-overs, five times): what every hand-over between
// two threads costs here. On this VM it moves with where the host places the two vCPUs (96–98 ns and
// 324–525 ns measured), and T5 with it. -1 where no other CPU is allowed. The caller is held on its
// current CPU during the measurement and gets its own CPU mask back afterwards.
double crossCpuRoundTripNs(int roundTrips = 20000);

// Peak resident set of this process so far (KiB), from /proc/self/status VmHWM (0 when unknown).
long peakRssKiB();

}  // namespace cleave::bench
