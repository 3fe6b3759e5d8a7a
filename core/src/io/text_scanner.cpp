#include "text_scanner.h"

#include "cleave/body.h"
#include "mesh_file_checks.h"

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>

namespace cleave::detail {

static_assert(kMaxCoordinateMagnitude == kMaxCoordinate, "a mesh that loads must fit in a body");

namespace {

enum class NumberStatus { ok, notANumber, outOfRange };

bool isDigit(char c) { return c >= '0' && c <= '9'; }

bool isBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Decimal syntax only (no nan/inf/hex); the magnitude is bounded from the digits before converting,
// because converting an overflowing literal would raise FE_OVERFLOW.
NumberStatus parseReal(std::string_view t, double& out) {
  std::size_t i = 0;
  bool negative = false;
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) negative = t[i++] == '-';
  bool anyDigit = false;
  bool nonzero = false;
  long long leadPower = 0;  // power of ten of the first nonzero digit
  long long intDigits = 0;
  for (; i < t.size() && isDigit(t[i]); ++i, ++intDigits) {
    anyDigit = true;
    if (!nonzero && t[i] != '0') {
      nonzero = true;
      leadPower = intDigits;  // fixed up below once the integer part's length is known
    }
  }
  if (nonzero) leadPower = intDigits - 1 - leadPower;
  if (i < t.size() && t[i] == '.') {
    ++i;
    for (long long frac = 1; i < t.size() && isDigit(t[i]); ++i, ++frac) {
      anyDigit = true;
      if (!nonzero && t[i] != '0') {
        nonzero = true;
        leadPower = -frac;
      }
    }
  }
  if (!anyDigit) return NumberStatus::notANumber;
  long long exponent = 0;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    bool negativeExponent = false;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) negativeExponent = t[i++] == '-';
    if (i == t.size() || !isDigit(t[i])) return NumberStatus::notANumber;
    for (; i < t.size() && isDigit(t[i]); ++i) exponent = std::min<long long>(exponent * 10 + (t[i] - '0'), 1'000'000);
    if (negativeExponent) exponent = -exponent;
  }
  if (i != t.size()) return NumberStatus::notANumber;
  if (!nonzero) {
    out = negative ? -0.0 : 0.0;
    return NumberStatus::ok;
  }
  const long long power = leadPower + exponent;
  if (power > 307) return NumberStatus::outOfRange;
  if (power < -300) {  // below the normal range: flushing to zero is exact enough for any mesh
    out = negative ? -0.0 : 0.0;
    return NumberStatus::ok;
  }
  const char* begin = t.data() + (t[0] == '+' ? 1 : 0);
  const auto [end, ec] = std::from_chars(begin, t.data() + t.size(), out);
  if (ec != std::errc() || end != t.data() + t.size()) return NumberStatus::notANumber;
  return NumberStatus::ok;
}

}  // namespace

std::string quoted(std::string_view token) {
  constexpr std::size_t kShown = 40;
  std::string s = "'";
  for (std::size_t i = 0; i < token.size() && i < kShown; ++i) {
    const unsigned char c = static_cast<unsigned char>(token[i]);
    s += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (token.size() > kShown) s += "...";
  return s + "'";
}

TextScanner::TextScanner(std::string_view text, std::string name, char commentChar, int firstLine)
    : text_(text), name_(std::move(name)), comment_(commentChar), line_(firstLine), tokenLine_(firstLine) {}

void TextScanner::skipBlanks(bool crossLines) {
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == '\n') {
      if (!crossLines) return;
      ++line_;
      ++pos_;
    } else if (isBlank(c)) {
      ++pos_;
    } else if (comment_ != '\0' && c == comment_) {
      while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    } else {
      return;
    }
  }
}

bool TextScanner::atEnd() {
  skipBlanks(true);
  return pos_ == text_.size();
}

bool TextScanner::atEndOfLine() {
  skipBlanks(false);
  return pos_ == text_.size() || text_[pos_] == '\n';
}

bool TextScanner::readToken(std::string_view& token, std::string_view what) {
  skipBlanks(true);
  if (pos_ == text_.size())  // reported at the last token's line, not past the final newline
    return fail("unexpected end of file, expected " + std::string(what));
  tokenLine_ = line_;
  const std::size_t begin = pos_;
  while (pos_ < text_.size()) {
    const char c = text_[pos_];
    if (c == '\n' || isBlank(c) || (comment_ != '\0' && c == comment_)) break;
    ++pos_;
  }
  token = text_.substr(begin, pos_ - begin);
  return true;
}

bool TextScanner::readInt(long long& value, std::string_view what) {
  std::string_view token;
  if (!readToken(token, what)) return false;
  const char* begin = token.data() + (token[0] == '+' ? 1 : 0);
  const char* end = token.data() + token.size();
  const auto [stop, ec] = std::from_chars(begin, end, value);
  if (ec == std::errc::result_out_of_range) return fail(std::string(what) + " " + quoted(token) + " is out of range");
  if (ec != std::errc() || stop != end)
    return fail("expected " + std::string(what) + " (an integer), got " + quoted(token));
  return true;
}

bool TextScanner::readIntInRange(int& value, long long low, long long high, std::string_view what) {
  long long v = 0;
  if (!readInt(v, what)) return false;
  if (v < low || v > high)
    return fail(std::string(what) + " " + std::to_string(v) + " is outside " + std::to_string(low) + ".." +
                std::to_string(high));
  value = static_cast<int>(v);
  return true;
}

bool TextScanner::readCount(long long& count, long long tokensPerRecord, std::string_view what) {
  return readInt(count, what) && checkCount(count, tokensPerRecord, what);
}

bool TextScanner::checkCount(long long count, long long tokensPerRecord, std::string_view what) {
  if (count < 0) return fail("negative " + std::string(what) + " " + std::to_string(count));
  if (count > kMaxMeshFileCount)
    return fail(std::string(what) + " " + std::to_string(count) + " exceeds the limit of " +
                std::to_string(kMaxMeshFileCount));
  // Every token needs at least one character and one separator before it.
  const long long needed = count * tokensPerRecord * 2;
  if (needed > static_cast<long long>(remainingBytes()))
    return fail(std::string(what) + " " + std::to_string(count) + " cannot fit in the remaining " +
                std::to_string(remainingBytes()) + " bytes of the file");
  return true;
}

bool TextScanner::readReal(double& value, std::string_view what) {
  std::string_view token;
  if (!readToken(token, what)) return false;
  switch (parseReal(token, value)) {
    case NumberStatus::ok:
      return true;
    case NumberStatus::outOfRange:
      return fail(std::string(what) + " " + quoted(token) + " overflows a double");
    case NumberStatus::notANumber:
      break;
  }
  return fail("expected " + std::string(what) + " (a finite number), got " + quoted(token));
}

bool TextScanner::readCoordinate(double& value, std::string_view what) {
  if (!readReal(value, what)) return false;
  if (std::abs(value) > kMaxCoordinateMagnitude)
    return fail(std::string(what) + " " + std::to_string(value) + " exceeds the coordinate limit of 1e12 (m)");
  return true;
}

bool TextScanner::expectEndOfLine(std::string_view after) {
  if (atEndOfLine()) return true;
  std::string_view token;
  readToken(token, "");
  return fail("unexpected " + quoted(token) + " after " + std::string(after));
}

bool TextScanner::expectEndOfLine(std::string_view after, long long index) {
  if (atEndOfLine()) return true;
  return expectEndOfLine(std::string(after) + " " + std::to_string(index));
}

void TextScanner::skipRestOfLine() {
  while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
}

bool TextScanner::fail(std::string_view problem) { return failAt(tokenLine_, problem); }

bool TextScanner::failAt(int line, std::string_view problem) {
  if (error_.empty()) error_ = name_ + ":" + std::to_string(line) + ": " + std::string(problem);
  return false;
}

Result<std::string> loadTextFile(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(status)) return Error{path + ": is a directory, not a mesh file"};
  if (!std::filesystem::exists(status)) return Error{path + ": cannot open file (no such file)"};
  if (!std::filesystem::is_regular_file(status)) return Error{path + ": cannot open file (not a regular file)"};
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) return Error{path + ": cannot read file: " + ec.message()};
  if (size > static_cast<std::uintmax_t>(kMaxMeshFileBytes))
    return Error{path + ": " + std::to_string(size) + " bytes, more than the " + std::to_string(kMaxMeshFileBytes) +
                 "-byte (256 MiB) limit for mesh files"};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open file"};
  std::string text(static_cast<std::size_t>(size), '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  if (static_cast<std::uintmax_t>(in.gcount()) != size || in.peek() != std::char_traits<char>::eof())
    return Error{path + ": cannot read file (it changed while it was read)"};
  if (auto cut = checkNotCutShort(text, path); !cut) return Error{cut.error()};
  return text;
}

Result<void> saveTextFile(const std::string& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Error{path + ": cannot open file for writing"};
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) return Error{path + ": cannot write file"};
  return {};
}

void appendReal(std::string& out, double value) {
  char buffer[32];
  const int n = std::snprintf(buffer, sizeof buffer, "%.17g", value);
  out.append(buffer, static_cast<std::size_t>(n));
}

bool hasRepeatedCorner(const Tet& tet) {
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      if (tet[i] == tet[j]) return true;
  return false;
}

}  // namespace cleave::detail
