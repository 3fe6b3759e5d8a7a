// libFuzzer entry point for cleave-run's regression-trace reader (demos/run/trace.h, parseTrace).
// Seeds: small traces derived from tests/regression/*.trace (fuzz_make_trace_seeds); crash files go to
// tests/data/fuzz_regressions/trace/, replayed by test_trace.
#include <cstddef>
#include <cstdint>

#include "fuzz_trace_target.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return cleave::fuzz::traceOne(data, size);
}
