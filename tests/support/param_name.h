// Names of parameterised test cells: a number as GoogleTest accepts it in a test name
// (%g, with '.' → 'p', '-' → 'm', '+' → 'P': 1e-05 → 1em05, 0.25 → 0p25).
#pragma once

#include <cstdio>
#include <string>

namespace cleave::test {

inline std::string paramLabel(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  std::string s = buf;
  for (char& c : s)
    if (c == '.' || c == '-' || c == '+') c = c == '.' ? 'p' : (c == '-' ? 'm' : 'P');
  return s;
}

}  // namespace cleave::test
