#!/usr/bin/env python3
"""Checks the comments of the C++ headers: they say what a thing is, not what it measured once.

Fails (exit 1, one line per problem naming file and line) when a comment in a header under
core/include, plugin/include or core/src (*.h, *.inc)
  - quotes a timing: a number followed by ms, µs, us or ns ("1.5 ms", "10-30 ms", "~10 µs"), or by
    milli-, micro- or nanoseconds;
  - puts the word "measured" next to a number (within a few words: "measured: 3.4 KB", "4 ms (measured)");
  - quotes a speed-up: a number glued to a times sign ("1.48×", "~7× cheaper"; "3×3" is a size and
    passes), "2x faster"-style ratios, or "speed-up of" / "a speed-up 1.9".
It also fails when a core public header (core/include/**.h) includes <thread>, <mutex> or
<condition_variable>: threads stay behind the TaskSystem interface (thread_pool.h holds a pimpl).

Only comments are read: code, string and character literals are skipped, so a design constant written
as code (`constexpr int kSpinMicroseconds = 100;`) is fine. Figures belong in docs/ and bench/results/.

Usage: check_headers.py [repository root]   (default: two folders above this script)
"""
import os
import re
import sys

HEADER_DIRS = ("core/include", "plugin/include", "core/src")
HEADER_EXTENSIONS = (".h", ".inc")
PUBLIC_CORE_DIR = "core/include"
FORBIDDEN_PUBLIC_INCLUDES = ("thread", "mutex", "condition_variable")

NUMBER = r"(?<![\w.])\d+(?:[.,]\d+)*"
TIMING = re.compile(NUMBER + r"\s*(?:ms|µs|μs|us|ns|(?:milli|micro|nano)-?seconds?)(?!\w)", re.IGNORECASE)
SPEEDUP_TIMES = re.compile(NUMBER + r"×(?![\d(])")
SPEEDUP_WORDS = re.compile(NUMBER + r"\s*[x×]\s+(?:faster|slower|cheaper|quicker|dearer|speed)", re.IGNORECASE)
SPEEDUP_OF = re.compile(r"\bspeed-?ups?\b(?:\s+of\b|[\s:=(~≈]+\d)", re.IGNORECASE)
MEASURED = re.compile(r"\bmeasured\b", re.IGNORECASE)
NUMERIC_TOKEN = re.compile(r"^[(\[~≈<>±+\-−]*\d")
MEASURED_WINDOW = 6  # whitespace-separated tokens either side of "measured"
INCLUDE = re.compile(r"^\s*#\s*include\s*<([^>]+)>")


def split_source(text):
    """Returns (comments, code): comments as a list of blocks, each a list of (line, text), and the
    code with comments and literals blanked (newlines kept, so line numbers stay)."""
    blocks = []
    code = []
    i, n, line = 0, len(text), 1
    current = None          # the block of consecutive // lines being collected
    last_comment_line = -2  # line of the last // comment, to join consecutive ones
    while i < n:
        c = text[i]
        nxt = text[i + 1] if i + 1 < n else ""
        if c == "/" and nxt == "/":
            j = i + 2
            parts = []
            while True:  # a // comment ends at the line end (a trailing backslash continues it)
                k = text.find("\n", j)
                k = n if k < 0 else k
                parts.append(text[j:k])
                if k < n and text[j:k].endswith("\\"):
                    j = k + 1
                    continue
                break
            if current is None or last_comment_line != line - 1:
                current = []
                blocks.append(current)
            for offset, part in enumerate(parts):
                current.append((line + offset, part))
            last_comment_line = line + len(parts) - 1
            consumed = text[i:k]
            code.append(re.sub(r"[^\n]", " ", consumed))
            line += consumed.count("\n")
            i = k
            continue
        if c == "/" and nxt == "*":
            k = text.find("*/", i + 2)
            k = n if k < 0 else k + 2
            body = text[i + 2:k - 2] if k <= n else text[i + 2:]
            block = [(line + offset, part) for offset, part in enumerate(body.split("\n"))]
            blocks.append(block)
            current = None
            consumed = text[i:k]
            code.append(re.sub(r"[^\n]", " ", consumed))
            line += consumed.count("\n")
            i = k
            continue
        if c == "R" and nxt == '"' and not (i > 0 and (text[i - 1].isalnum() or text[i - 1] == "_")
                                           and not re.search(r"(?<![\w])(?:u8|u|U|L)$", text[:i])):
            m = re.match(r'R"([^()\\\s]{0,16})\(', text[i:])
            if m:
                end = text.find(")" + m.group(1) + '"', i + m.end())
                end = n if end < 0 else end + len(m.group(1)) + 2
                consumed = text[i:end]
                code.append(re.sub(r"[^\n]", " ", consumed))
                line += consumed.count("\n")
                i = end
                continue
        if c == '"' or (c == "'" and not is_digit_separator(text, i)):
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            code.append(c + " " * (j - i - 2) + c if j - i >= 2 else text[i:j])
            i = j
            continue
        if c == "\n":
            line += 1
        code.append(c)
        i += 1
    return blocks, "".join(code)


def is_digit_separator(text, i):
    """A ' inside a number (10'000'000) rather than the start of a character literal."""
    if i == 0:
        return False
    prev = text[i - 1]
    if not (prev.isalnum() or prev == "_"):
        return False
    # u8'x', u'x', U'x', L'x' are character literals with an encoding prefix.
    return not re.search(r"(?<![\w])(?:u8|u|U|L)$", text[max(0, i - 3):i])


def comment_problems(block):
    """Yields (line, message) for the figures one comment block quotes."""
    text = "\n".join(part for _, part in block)
    starts = []
    pos = 0
    for number, part in block:
        starts.append((pos, number))
        pos += len(part) + 1

    def line_at(offset):
        number = block[0][0]
        for start, n in starts:
            if start <= offset:
                number = n
        return number

    found = []
    for pattern, what in ((TIMING, "a timing"), (SPEEDUP_TIMES, "a speed-up"), (SPEEDUP_WORDS, "a speed-up"),
                          (SPEEDUP_OF, "a speed-up")):
        for m in pattern.finditer(text):
            found.append((m.start(), what, m.group(0)))
    tokens = [(m.start(), m.group(0)) for m in re.finditer(r"\S+", text)]
    for m in MEASURED.finditer(text):
        index = next(k for k, (start, tok) in enumerate(tokens) if start <= m.start() < start + len(tok))
        near = tokens[max(0, index - MEASURED_WINDOW):index] + tokens[index + 1:index + 1 + MEASURED_WINDOW]
        numbers = [tok for _, tok in near if NUMERIC_TOKEN.match(tok)]
        if numbers or re.search(r"\d", re.sub(r"(?i)measured", "", tokens[index][1])):
            found.append((m.start(), "a measurement", " ".join(tok for _, tok in tokens[
                max(0, index - 2):index + 3])))
    seen = set()
    for offset, what, snippet in sorted(found):
        number = line_at(offset)
        if (number, what) in seen:
            continue
        seen.add((number, what))
        yield number, "comment quotes %s ('%s'): say what it is and its units; figures go to docs/ or " \
                      "bench/results/" % (what, snippet.replace("\n", " ").strip())


def headers(root):
    for top in HEADER_DIRS:
        base = os.path.join(root, top)
        for folder, dirs, files in os.walk(base):
            dirs.sort()
            for name in sorted(files):
                if name.endswith(HEADER_EXTENSIONS):
                    yield os.path.join(folder, name)


def main(argv):
    root = argv[1] if len(argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    root = os.path.realpath(root)
    problems = []
    files = list(headers(root))
    if not files:
        problems.append("%s: no headers found under %s" % (root, ", ".join(HEADER_DIRS)))
    for path in files:
        rel = os.path.relpath(path, root)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        blocks, code = split_source(text)
        for block in blocks:
            for number, message in comment_problems(block):
                problems.append("%s:%d: %s" % (rel, number, message))
        if rel.replace(os.sep, "/").startswith(PUBLIC_CORE_DIR + "/"):
            for number, line in enumerate(code.split("\n"), start=1):
                m = INCLUDE.match(line)
                if m and m.group(1).strip() in FORBIDDEN_PUBLIC_INCLUDES:
                    problems.append("%s:%d: core public header includes <%s> (threads stay behind TaskSystem; "
                                    "keep them in core/src)" % (rel, number, m.group(1).strip()))
    for p in problems:
        print(p)
    if problems:
        print("check_headers: %d problem(s) in %d header(s)" % (len(problems), len(files)))
        return 1
    print("check_headers: %d headers under %s quote no timings" % (len(files), ", ".join(HEADER_DIRS)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
