#!/usr/bin/env python3
"""The C++ sources follow .clang-format: `clang-format --dry-run --Werror` over every C++ file of
include/, src/, tests/, examples/ and python/. Fails with the list of files and the command that formats them.

usage: check_format.py CLANG_FORMAT SOURCE_DIR
"""
import pathlib
import subprocess
import sys


def main() -> int:
    clang_format, root = sys.argv[1], pathlib.Path(sys.argv[2])
    files = sorted(str(p) for d in ("include", "src", "tests", "examples", "python")
                   for p in (root / d).rglob("*")
                   if p.suffix in (".hpp", ".cpp", ".h", ".cc") and p.is_file())
    if not files:
        print(f"no C++ sources under {root}", file=sys.stderr)
        return 1
    bad = []
    for i in range(0, len(files), 50):
        chunk = files[i:i + 50]
        run = subprocess.run([clang_format, "--dry-run", "--Werror", *chunk],
                             capture_output=True, text=True)
        if run.returncode != 0:
            bad += [f for f in chunk
                    if subprocess.run([clang_format, "--dry-run", "--Werror", f],
                                      capture_output=True).returncode != 0]
    if bad:
        print(f"{len(bad)} of {len(files)} files are not formatted; run from {root}:", file=sys.stderr)
        print(f"  {clang_format} -i " + " ".join(str(pathlib.Path(f).relative_to(root)) for f in bad),
              file=sys.stderr)
        return 1
    print(f"{len(files)} files formatted")
    return 0


if __name__ == "__main__":
    sys.exit(main())
