#!/usr/bin/env python3
"""Checks docs/reliability.md against the program and the adversarial harness.

Usage: check_reliability.py OBSTAB RELIABILITY.md ADVERSARIAL_DIR

1. The "Limits of work" table: each row's probe is run. A probe `obstab ...` must exit 2 (or the
   code written after it, "(exit 1)") with one `error:` line on stderr that quotes the row's limit
   (the first number of the "limit" column, in any decimal form of the same value). A probe
   "harness case: `NAME`" must name an existing case of tests/adversarial (which runs it).
2. The harness table: the "cases" count of each row equals the number of cases the harness
   generates for the families named in the row (`run_adversarial.py --list`), and the "all" row
   the total. On a mismatch the message gives the counts to write.
Prints one line per problem and exits 1 when there is one.
"""
import os
import re
import shlex
import subprocess
import sys

NUMBER = re.compile(r"[-+]?(?:\d+(?:\.\d+)?|(?<![\d.])\.\d+)(?:[eE][-+]?\d+)?")


def table_after(text, heading):
    """Rows (lists of cells) of the first Markdown table after the heading."""
    part = text.split(heading, 1)[1]
    rows, started = [], False
    for line in part.splitlines():
        if line.startswith("|"):
            started = True
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            if not all(re.fullmatch(r"-+", c) for c in cells):
                rows.append(cells)
        elif started:
            break
    return rows[1:]  # without the header


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 2
    obstab, doc, adversarial = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
    with open(doc, encoding="utf-8") as f:
        text = f.read()
    problems = []
    runner = os.path.join(adversarial, "run_adversarial.py")
    listing = subprocess.run([sys.executable, runner, obstab, adversarial, "--list"], capture_output=True,
                             text=True, check=True).stdout.splitlines()
    cases = [re.match(r"^(\S+)\s+exit \[?[\d, ]+\]?\s+(.*)$", line) for line in listing[:-1]]
    names = {m.group(2) for m in cases if m}
    families = [m.group(1) for m in cases if m]

    limits = table_after(text, "## Limits of work")
    if not limits:
        problems.append("no table under '## Limits of work'")
    for work, limit, _raise, probe in limits:
        m = NUMBER.search(limit)
        if not m:
            problems.append(f"limit of '{work}' has no number: {limit!r}")
            continue
        value = float(m.group(0))
        harness = re.fullmatch(r"harness case: `(.+)`", probe)
        if harness:
            if harness.group(1) not in names:
                problems.append(f"'{work}': no harness case named {harness.group(1)!r}")
            continue
        pm = re.fullmatch(r"`obstab (.+)`(?: \(exit (\d)\))?", probe)
        if not pm:
            problems.append(f"'{work}': probe {probe!r} is neither `obstab ...` nor a harness case")
            continue
        expected = int(pm.group(2) or 2)
        args = shlex.split(pm.group(1))
        proc = subprocess.run([obstab] + args, capture_output=True, text=True, timeout=60,
                              stdin=subprocess.DEVNULL)
        lines = proc.stderr.splitlines()
        errors = [l for l in lines if l.startswith("error: ")]
        if proc.returncode != expected or len(errors) != 1:
            problems.append(f"'{work}': `obstab {pm.group(1)}` exited {proc.returncode} (expected "
                            f"{expected}) with stderr {proc.stderr[:300]!r}")
            continue
        if not any(float(tok) == value for tok in NUMBER.findall(errors[0])):
            problems.append(f"'{work}': the message does not quote the documented limit {m.group(0)}: "
                            f"{errors[0][:300]!r}")

    counted = table_after(text, "## The adversarial harness")
    if not counted:
        problems.append("no table under '## The adversarial harness'")
    for row in counted:
        label, count = row[0], row[1]
        wanted = re.findall(r"`([\w.]+)`", label)
        if label == "all":
            actual = len(families)
        else:
            actual = sum(1 for f in families if f in wanted)
        if str(actual) != count:
            problems.append(f"harness table: the row {label} says {count} cases, the harness has {actual} "
                            f"(update docs/reliability.md)")

    for p in problems:
        print(p)
    print(f"{len(limits)} limits, {len(counted)} harness rows checked; {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
