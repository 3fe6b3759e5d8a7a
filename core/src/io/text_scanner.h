// Mesh file text: TextScanner, a whitespace tokenizer that tracks line numbers and reports
// "<file>:<line>: <problem>" errors (numbers are validated before conversion so no FP trap can fire),
// and the whole-file load and save helpers the readers and writers share.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "cleave/result.h"
#include "cleave/types.h"

namespace cleave::detail {

// Largest element or node count a mesh file may declare; checked before anything is allocated.
inline constexpr long long kMaxMeshFileCount = 50'000'000;
// Coordinates beyond this (m) are refused: it is the most a body may hold (kMaxCoordinate in
// cleave/body.h), so a mesh that loads is never frozen for its coordinates at its first step.
inline constexpr double kMaxCoordinateMagnitude = 1e12;
// Mesh files larger than this are refused, before any of it is read (bytes; 256 MiB, about 5 M TetGen
// nodes, far beyond a real-time body), so a huge or garbage file costs no read and no memory.
inline constexpr long long kMaxMeshFileBytes = 1LL << 28;

class TextScanner {
 public:
  // commentChar starts a comment running to the end of the line; '\0' means the format has none.
  TextScanner(std::string_view text, std::string name, char commentChar = '\0', int firstLine = 1);

  // True when only whitespace and comments remain.
  bool atEnd();
  // True when the current line holds no further token.
  bool atEndOfLine();

  bool readToken(std::string_view& token, std::string_view what);
  bool readInt(long long& value, std::string_view what);
  // An int in [low, high].
  bool readIntInRange(int& value, long long low, long long high, std::string_view what);
  // A non-negative count ≤ kMaxMeshFileCount whose records of tokensPerRecord tokens fit in the rest of the text.
  bool readCount(long long& count, long long tokensPerRecord, std::string_view what);
  // The checks of readCount for a count read earlier, once the record size is known.
  bool checkCount(long long count, long long tokensPerRecord, std::string_view what);
  bool readReal(double& value, std::string_view what);
  // A finite real with magnitude ≤ kMaxCoordinateMagnitude.
  bool readCoordinate(double& value, std::string_view what);
  // Fails when the current line holds another token; `after` names what was just read.
  bool expectEndOfLine(std::string_view after);
  // As above, naming the record "<after> <index>" (built only on failure, records are many).
  bool expectEndOfLine(std::string_view after, long long index);
  void skipRestOfLine();

  // Records a problem at the line of the last token and returns false.
  bool fail(std::string_view problem);
  // Records a problem at an explicit line and returns false.
  bool failAt(int line, std::string_view problem);
  Error error() const { return Error{error_}; }
  const std::string& name() const { return name_; }
  int line() const { return tokenLine_; }
  std::size_t remainingBytes() const { return text_.size() - pos_; }

 private:
  void skipBlanks(bool crossLines);
  std::string_view text_;
  std::string name_;
  char comment_;
  std::size_t pos_ = 0;
  int line_;
  int tokenLine_;
  std::string error_;
};

// The whole file as text: refuses, naming the path, a directory, a missing file, one over
// kMaxMeshFileBytes (before reading it) and one cut short inside its last number (checkNotCutShort).
Result<std::string> loadTextFile(const std::string& path);
// Replaces the file's content, or "<path>: cannot write file".
Result<void> saveTextFile(const std::string& path, std::string_view text);
// Appends a double with round-trip precision (%.17g).
void appendReal(std::string& out, double value);

// True when a tet names the same vertex twice; readers report it with the line number.
bool hasRepeatedCorner(const Tet& tet);

// A token as shown in an error: quoted, and shortened so binary garbage cannot flood the message.
std::string quoted(std::string_view token);

}  // namespace cleave::detail
