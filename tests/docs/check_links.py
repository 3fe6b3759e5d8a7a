#!/usr/bin/env python3
"""Checks the repository's Markdown: README.md and docs/*.md.

Fails (exit 1, one line per problem naming file, line and target) when
  - a relative link or image, [text](target) or ![alt](target) (also <img src="..."> / <a href="...">
    and reference definitions "[id]: target"), names a file or folder that does not exist, or one that
    resolves outside the repository root (absolute paths and unknown URL schemes count as outside);
  - a file mentions a path outside the repository that the docs used to cite (the starting notes'
    folder and two of its files, spelled out in FORBIDDEN);
  - README.md is larger than 10,240 bytes.
http(s) and mailto links and pure #anchors are skipped; a #fragment is stripped before the check.
Links inside fenced code blocks and `code spans` are not links and are ignored.

Usage: check_links.py [repository root]   (default: two folders above this script)
"""
import os
import re
import sys
from urllib.parse import unquote

README_MAX_BYTES = 10240
# Spelled in pieces so that this file does not itself name them.
FORBIDDEN = ("../" + "shared", "ALGORITHM" + ".md", "design/" + "BENCHMARKS.md")

INLINE_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*(<[^>]*>|[^)\s]+)(?:\s+(?:\"[^\"]*\"|'[^']*'|\([^)]*\)))?\s*\)")
REFERENCE_DEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*(<[^>]*>|\S+)")
HTML_ATTR = re.compile(r"<(?:img|a|source)\b[^>]*?\b(?:src|href)\s*=\s*(\"[^\"]*\"|'[^']*')", re.IGNORECASE)
CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1")
FENCE = re.compile(r"^\s{0,3}(`{3,}|~{3,})")
SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


def markdown_files(root):
    files = [os.path.join(root, "README.md")]
    docs = os.path.join(root, "docs")
    if os.path.isdir(docs):
        files += sorted(os.path.join(docs, f) for f in os.listdir(docs) if f.endswith(".md"))
    return files


def links(text):
    """Yields (line number, target) for every link outside code."""
    fence = None
    for number, line in enumerate(text.splitlines(), start=1):
        m = FENCE.match(line)
        if fence is not None:
            if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= len(fence):
                fence = None
            continue
        if m:
            fence = m.group(1)
            continue
        line = CODE_SPAN.sub("", line)
        for pattern in (INLINE_LINK, HTML_ATTR):
            for m in pattern.finditer(line):
                yield number, m.group(1).strip("<>\"'")
        m = REFERENCE_DEF.match(line)
        if m:
            yield number, m.group(1).strip("<>")


def check_target(root, md_file, target):
    """Returns None when the target is fine (or skipped), else the reason it is not."""
    if not target or target.startswith("#"):
        return None
    lower = target.lower()
    if lower.startswith(("http://", "https://", "mailto:")):
        return None
    if SCHEME.match(target):
        return "URL scheme other than http(s)/mailto (a file outside the repository?)"
    path = unquote(target.split("#", 1)[0].split("?", 1)[0])
    if not path:
        return None
    if path.startswith("/") or os.path.isabs(path):
        return "absolute path (links must be relative to the file's folder)"
    resolved = os.path.realpath(os.path.join(os.path.dirname(md_file), path))
    if os.path.commonpath([resolved, root]) != root:
        return "resolves outside the repository root (%s)" % resolved
    if not os.path.exists(resolved):
        return "does not exist (%s)" % os.path.relpath(resolved, root)
    return None


def main(argv):
    root = argv[1] if len(argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    root = os.path.realpath(root)
    problems = []
    checked = 0
    files = markdown_files(root)
    for md_file in files:
        rel = os.path.relpath(md_file, root)
        if not os.path.isfile(md_file):
            problems.append("%s: missing" % rel)
            continue
        with open(md_file, encoding="utf-8") as f:
            text = f.read()
        for number, line in enumerate(text.splitlines(), start=1):
            for word in FORBIDDEN:
                if word in line:
                    problems.append("%s:%d: mentions '%s' (not in the repository)" % (rel, number, word))
        for number, target in links(text):
            checked += 1
            reason = check_target(root, md_file, target)
            if reason:
                problems.append("%s:%d: link target '%s' %s" % (rel, number, target, reason))
    readme = os.path.join(root, "README.md")
    if os.path.isfile(readme):
        size = os.path.getsize(readme)
        if size > README_MAX_BYTES:
            problems.append("README.md: %d bytes, more than %d" % (size, README_MAX_BYTES))
    for p in problems:
        print(p)
    if problems:
        print("check_links: %d problem(s) in %d file(s)" % (len(problems), len(files)))
        return 1
    print("check_links: %d links in %d files resolve inside %s" % (checked, len(files), root))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
