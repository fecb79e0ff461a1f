#!/usr/bin/env python3
"""Runs the `obstab` examples of README.md and docs/*.md, and compares two programs on them.

Usage:
  doc_examples.py REPO_ROOT --list                 the example commands, one per line
  doc_examples.py REPO_ROOT OBSTAB                 runs each example; fails on an exit code other
                                                   than 0 (1 for `check`, which reports a failed
                                                   requirement that way)
  doc_examples.py REPO_ROOT OLD_OBSTAB NEW_OBSTAB  runs each example with both programs and fails
                                                   unless stdout, the exit code and every file the
                                                   command writes are byte-identical

An example is a line of a fenced code block that starts with `obstab ` (or
`./build/release/obstab `), joined with its backslash continuations; the trailing `# comment` is
dropped; `a && b` gives two examples. Lines with a placeholder (`[...]`, `a|b`, FILE, PU, KEY, $VARIABLE) are skipped, and so is
`reproduce` unless --with-reproduce is given (it takes about a minute). The examples of one file
run in order in one fresh directory per program, so that `init --out my.toml` precedes
`--config my.toml`; an edit the text asks for (`$EDITOR my.toml`) is not made, and an example
whose --config or --scenario-file names a file of the user's that no example writes is skipped. tune's timing lines
(`seconds`, `evaluations per second`) are left out of the comparison: they measure the machine.
Prints one line per example and exits 1 when one fails.
"""
import glob
import os
import re
import shlex
import subprocess
import sys
import tempfile

PLACEHOLDER = re.compile(r"\[|\||\bFILE\b|\bPU\b|\bKEY\b|\$[A-Z]|\.\.\.")
TIMING = re.compile(rb'^.*("seconds"|seconds:|evaluations per second|"evaluations_per_second").*$', re.M)


def examples(root):
    """(file, [command arguments]) in document order."""
    files = [os.path.join(root, "README.md")] + sorted(glob.glob(os.path.join(root, "docs", "*.md")))
    found = []
    for path in files:
        with open(path, encoding="utf-8") as f:
            text = f.read()
        for block in re.findall(r"^```[a-z]*\n(.*?)^```", text, flags=re.M | re.S):
            lines = block.splitlines()
            i = 0
            while i < len(lines):
                line = lines[i]
                while line.rstrip().endswith("\\") and i + 1 < len(lines):
                    i += 1
                    line = line.rstrip()[:-1] + " " + lines[i].strip()
                i += 1
                line = re.sub(r"\s+#.*$", "", line)
                for part in line.split("&&"):
                    m = re.match(r"\s*(?:\./build/release/)?obstab (.*)$", part)
                    if not m or PLACEHOLDER.search(m.group(1)):
                        continue
                    found.append((os.path.relpath(path, root), shlex.split(m.group(1))))
    return found


def run(obstab, args, cwd):
    """stdout, exit code and the files of cwd after the command (name -> bytes)."""
    r = subprocess.run([obstab, "--quiet"] + args, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       timeout=600)
    files = {}
    for base, _, names in os.walk(cwd):
        for name in names:
            p = os.path.join(base, name)
            with open(p, "rb") as f:
                files[os.path.relpath(p, cwd)] = f.read()
    return r.stdout, r.returncode, r.stderr, files


def comparable(args, data):
    return TIMING.sub(b"", data) if args[:1] == ["tune"] else data


def main(argv):
    if len(argv) < 3:
        sys.exit(__doc__)
    root = argv[1]
    with_reproduce = "--with-reproduce" in argv
    programs = [os.path.abspath(a) for a in argv[2:] if not a.startswith("--")]
    todo = [(f, a) for f, a in examples(root) if with_reproduce or a[:1] != ["reproduce"]]
    if "--list" in argv:
        for f, a in todo:
            print(f"{f}: obstab {shlex.join(a)}")
        return 0
    if len(programs) not in (1, 2):
        sys.exit(__doc__)
    failures = skipped = 0
    with tempfile.TemporaryDirectory() as tmp:
        dirs = {}
        for f, a in todo:
            inputs = [a[i + 1] for i in range(len(a) - 1) if a[i] in ("--config", "--scenario-file")]
            if any(not os.path.exists(os.path.join(dirs.setdefault((f, 0), tempfile.mkdtemp(dir=tmp)), n))
                   for n in inputs):
                skipped += 1
                print(f"skipped (input of the user's): {f}: obstab {shlex.join(a)}")
                continue
            results = []
            for k, program in enumerate(programs):
                d = dirs.setdefault((f, k), tempfile.mkdtemp(dir=tmp))
                results.append(run(program, a, d))
            out, rc, err, files = results[0]
            problem = ""
            allowed = (0, 1) if a[:1] == ["check"] or "check" in a[:3] else (0,)
            if rc not in allowed:
                problem = f"exit {rc}: {err.decode(errors='replace').strip()[:300]}"
            elif len(results) == 2:
                out2, rc2, _, files2 = results[1]
                if rc2 != rc:
                    problem = f"exit {rc} vs {rc2}"
                elif comparable(a, out) != comparable(a, out2):
                    problem = "stdout differs"
                elif set(files) != set(files2):
                    problem = f"files differ: {sorted(set(files) ^ set(files2))}"
                else:
                    changed = [n for n in files if comparable(a, files[n]) != comparable(a, files2[n])]
                    if changed:
                        problem = f"file contents differ: {changed}"
            status = "FAIL " + problem if problem else "ok"
            failures += bool(problem)
            print(f"{status}: {f}: obstab {shlex.join(a)}")
    print(f"{len(todo) - failures - skipped} of {len(todo)} examples ok, {failures} failed, {skipped} skipped")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
