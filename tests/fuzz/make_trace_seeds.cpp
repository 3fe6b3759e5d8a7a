// Writes the trace fuzzer's seed corpus: for every trace given, small valid traces derived from it
// (fuzz_trace_target.h, traceSeeds). Usage: fuzz_make_trace_seeds <out dir> <trace>...
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_trace_target.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s <out dir> <trace>...\n", argv[0]);
    return 2;
  }
  const std::filesystem::path out = argv[1];
  std::filesystem::create_directories(out);
  int written = 0;
  for (int a = 2; a < argc; ++a) {
    std::ifstream in(argv[a], std::ios::binary);
    const std::vector<std::uint8_t> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    const auto t = cleave::run::parseTrace(bytes, argv[a]);
    if (!t) {
      std::fprintf(stderr, "%s\n", t.error().c_str());
      return 1;
    }
    int k = 0;
    for (const auto& seed : cleave::fuzz::traceSeeds(t.value())) {
      const auto name = out / (std::filesystem::path(argv[a]).stem().string() + "-" + std::to_string(k++) + ".trace");
      std::ofstream(name, std::ios::binary).write(reinterpret_cast<const char*>(seed.data()), std::streamsize(seed.size()));
      ++written;
    }
  }
  std::printf("%d trace seeds in %s\n", written, out.string().c_str());
  return 0;
}
