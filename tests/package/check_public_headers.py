#!/usr/bin/env python3
"""Checks that the installed headers (include/obstab/) hold the API only.

usage: check_public_headers.py SOURCE_DIR

Fails, naming file and line, when a public header contains compiler-specific kernel code (GCC/Clang
vector extensions, `#pragma GCC`, `__attribute__`) or the library's thread loop (`parallel_for`):
those live in the private headers under src/ (docs/architecture.md, "Targets").
"""
import pathlib
import re
import sys

FORBIDDEN = [
    (re.compile(r"__attribute__"), "compiler attribute (vector extension)"),
    (re.compile(r"^\s*#\s*pragma\s+GCC"), "#pragma GCC"),
    (re.compile(r"\bparallel_for\b"), "the library's thread loop parallel_for"),
]


def main() -> int:
    root = pathlib.Path(sys.argv[1]) / "include" / "obstab"
    headers = sorted(root.rglob("*.hpp"))
    if not headers:
        print(f"no headers under {root}")
        return 1
    problems = []
    for h in headers:
        for n, line in enumerate(h.read_text(encoding="utf-8").splitlines(), 1):
            for pattern, what in FORBIDDEN:
                if pattern.search(line):
                    problems.append(f"{h.relative_to(root.parent.parent)}:{n}: {what}: {line.strip()}")
    for p in problems:
        print(p)
    print(f"{len(headers)} public headers, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
