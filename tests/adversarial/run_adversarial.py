#!/usr/bin/env python3
"""Adversarial harness of the obstab command: hostile values, files, output targets and signals.

Usage: run_adversarial.py OBSTAB DATA_DIR [--family NAME ...] [--stride N] [--time-scale X]
                          [--list] [--observed FILE]

The cases are generated at run time from the data files in DATA_DIR (cases.json: the values,
the commands and the hand-written cases; expected_fail.json: known failures with their reason)
and from the binary itself:
  - every key of `obstab keys --format json`, each value class of its type, given by --set and
    by a --config file, run with the cheapest command that reads the key;
  - every numeric and choice option of every command found by walking `obstab --help`;
so a key or an option is covered the day it is added.

Families (--family; default all): set.<first key component> (set.analysis, set.pmsm, set.im,
set.sim), file (every key through a --config TOML file), options.<group> (options.pmsm,
options.im, options.sim for simulate and validate, options.other for the rest), toml (hostile
TOML files), out (special and linked --out targets, concurrent writers), signals (SIGINT,
SIGTERM, SIGHUP during the computation and during the write). --stride N keeps every N-th case
of each family (the sanitizer build runs a bounded subset); --time-scale X multiplies the time
limits (sanitizer overhead). --list prints the cases without running them. --observed FILE writes
{case name: exit code} of the run (to review and pin the expectation of in-range values).

Each case states its expected exit code (a list where the outcome depends on the value's
physics and is not yet pinned in cases.json "pinned") and is checked for:
  - no crash (a signal other than the one the case sends), no hang: at most 5 s of CPU (the
    limit of work) and 20 s of wall-clock time (hangs and blocking; the machine may be shared);
  - exit 2: stderr is exactly one line "error: ..." that names the key or option and contains
    the value as typed (its first 80 characters);
  - exit 1: exactly one "error:" line on stderr (for a key case it names the key);
  - exit 0: no "error:" line;
  - no NaN or Inf in stdout or in any file the run wrote;
  - exit != 0: no file left behind (the directory holds what the case made before the run);
  - never a temporary (".tmp.") file left behind; no sanitizer report.
A case listed in expected_fail.json that fails is reported XFAIL with its reason; one that
passes is an error (XPASS: remove the entry).
"""
import argparse
import json
import math
import os
import re
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time

TIME_LIMIT = 5.0  # seconds of CPU per case (Release build)
WALL_FACTOR = 4.0  # the wall-clock limit (hangs, blocking) is 4x that: the machine may be shared
NONFINITE = re.compile(r"(?<![A-Za-z0-9_])[-+]?(nan|inf|infinity)(?![A-Za-z0-9_])", re.I)
SANITIZER = re.compile(r"runtime error:|AddressSanitizer|LeakSanitizer|UndefinedBehaviorSanitizer")
ECHO = 80  # the CLI cuts echoed words at 80 characters


# ------------------------------------------------------------------------------ running one case

def make_text(spec):
    """A string from a case: a string, or {"prefix", "repeat": s, "count": n, "suffix"}, where s may
    hold "{i}" (replaced by 0 .. n-1)."""
    if isinstance(spec, str):
        return spec
    repeat, count = spec.get("repeat", ""), spec.get("count", 1)
    body = "".join(repeat.replace("{i}", str(i)) for i in range(count)) if "{i}" in repeat else repeat * count
    return spec.get("prefix", "") + body + spec.get("suffix", "")


def make_content(spec):
    return make_text(spec).encode("utf-8", "surrogatepass")


def make_args(args, tmp):
    """The argument list of a case: strings, generated strings (see make_text) and
    {"times": n, "args": [...]} (the list repeated n times); "{dir}" is the case's directory."""
    out = []
    for a in args:
        if isinstance(a, dict) and "times" in a:
            out += make_args(a["args"], tmp) * a["times"]
        else:
            out.append(make_text(a).replace("{dir}", tmp))
    return out


def snapshot(directory):
    names = set()
    for root, dirs, files in os.walk(directory):
        for n in dirs + files:
            names.add(os.path.relpath(os.path.join(root, n), directory))
    return names


def written_files(directory, before):
    """Regular files (not links, not FIFOs) that are new or changed since the case started."""
    out = []
    for root, _dirs, files in os.walk(directory):
        for n in files:
            path = os.path.join(root, n)
            if os.path.islink(path) or not os.path.isfile(path):
                continue
            rel = os.path.relpath(path, directory)
            if rel not in before or os.path.getmtime(path) >= before[rel]:
                out.append(path)
    return out


NUMBER = re.compile(r"[-+]?(?:\d+(?:\.\d+)?|(?<![\d.])\.\d+)(?:[eE][-+]?\d+)?")


def same_number_in(line, typed):
    """True when the line quotes the typed number in the project's canonical form: the shortest
    decimal that reads back to the same double (1e308 -> "1e+308", 99999999999999999999999 ->
    "1e+23"), which is how messages of checks made after parsing show a value."""
    try:
        value = float(typed)
    except ValueError:
        return False
    if not math.isfinite(value) or not NUMBER.fullmatch(typed.strip()):
        return False
    return any(float(tok) == value for tok in NUMBER.findall(line))


def check_error_line(err, code, case):
    failures = []
    lines = err.splitlines()
    error_lines = [l for l in lines if l.startswith("error: ")]
    if code == 2:
        if len(lines) != 1 or len(error_lines) != 1:
            failures.append(f"exit 2: stderr must be exactly one 'error: ' line, got {len(lines)} lines")
    elif code == 1:
        if len(error_lines) != 1:
            failures.append(f"exit 1: stderr must have exactly one 'error: ' line, got {len(error_lines)}")
    elif code == 0 and error_lines:
        failures.append("exit 0 but stderr has an 'error:' line")
    if code in (1, 2) and error_lines:
        line = error_lines[0]
        names = case.get("names_1" if code == 1 else "names", [])
        for needle in map(make_text, names):
            if needle[:ECHO] not in line and not same_number_in(line, needle):
                failures.append(f"the error line does not contain {needle[:ECHO]!r}")
    return failures


def run_plain(obstab, case, tmp, time_scale):
    """Runs the case's command (or commands, for concurrent writers). Returns (code, out, err, secs)."""
    args = make_args(case["args"], tmp)
    limit = case.get("timeout", TIME_LIMIT) * time_scale * WALL_FACTOR
    start = time.monotonic()
    copies = case.get("concurrent", 1)
    procs = [subprocess.Popen([obstab] + args, cwd=tmp, stdin=subprocess.DEVNULL,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE) for _ in range(copies)]
    results = []
    for p in procs:
        try:
            out, err = p.communicate(timeout=max(0.1, limit - (time.monotonic() - start)))
        except subprocess.TimeoutExpired:
            for q in procs:
                q.kill()
                q.communicate()
            return None, b"", b"", time.monotonic() - start
        results.append((p.returncode, out, err))
    secs = time.monotonic() - start
    # Concurrent copies must all agree; report the first that differs from the expectation.
    for code, out, err in results:
        if code != results[0][0]:
            return code, out, err, secs
    return results[0][0], results[0][1], results[0][2], secs


def run_signal(obstab, case, tmp, time_scale):
    """Starts the command, sends case["signal"] during the computation or during the write."""
    args = make_args(case["args"], tmp)
    limit = case.get("timeout", TIME_LIMIT) * time_scale * WALL_FACTOR
    signum = getattr(signal, case["signal"])
    start = time.monotonic()
    # A fresh process group, so that the test's own SIGINT disposition is not inherited from a
    # background shell job (POSIX shells start those with SIGINT ignored).
    p = subprocess.Popen([obstab] + args, cwd=tmp, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, restore_signals=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    sent_during = None
    while p.poll() is None and time.monotonic() - start < limit:
        temporaries = [n for n in os.listdir(tmp) if ".tmp." in n]
        if case["when"] == "write" and temporaries:
            sent_during = "write"
            break
        if case["when"] == "compute" and time.monotonic() - start >= case.get("delay", 0.3):
            sent_during = "write" if temporaries else "compute"
            break
        time.sleep(0.001)
    if sent_during is not None and p.poll() is None:
        p.send_signal(signum)
    try:
        out, err = p.communicate(timeout=max(0.1, limit - (time.monotonic() - start)))
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        return None, b"", b"", time.monotonic() - start, sent_during
    return p.returncode, out, err, time.monotonic() - start, sent_during


def run_case(obstab, case, time_scale):
    failures = []
    with tempfile.TemporaryDirectory(prefix="obstab_adv_") as tmp:
        for name, spec in case.get("files", {}).items():
            with open(os.path.join(tmp, name), "wb") as f:
                f.write(make_content(spec))
        for name in case.get("dirs", []):
            os.mkdir(os.path.join(tmp, name))
        for name, target in case.get("symlinks", {}).items():
            os.symlink(target, os.path.join(tmp, name))
        fifo_data, readers = {}, []
        for name, delay in case.get("fifos", {}).items():
            path = os.path.join(tmp, name)
            os.mkfifo(path)

            def drain(path=path, name=name, delay=delay):
                time.sleep(delay)
                with open(path, "rb") as f:
                    fifo_data[name] = f.read()

            readers.append(threading.Thread(target=drain, daemon=True))
            readers[-1].start()
        before_names = snapshot(tmp)
        time.sleep(0.01)  # distinct mtimes for files the run writes
        before_mtimes = {n: os.path.getmtime(os.path.join(tmp, n)) + 0.005 for n in before_names
                         if os.path.isfile(os.path.join(tmp, n)) and not os.path.islink(os.path.join(tmp, n))}
        sent_during = None
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_before = usage.ru_utime + usage.ru_stime
        if "signal" in case:
            code, out, err, secs, sent_during = run_signal(obstab, case, tmp, time_scale)
        else:
            code, out, err, secs = run_plain(obstab, case, tmp, time_scale)
        for name in case.get("fifos", {}):
            if name not in fifo_data:  # never opened by the command: release the reader
                try:
                    os.close(os.open(os.path.join(tmp, name), os.O_WRONLY | os.O_NONBLOCK))
                except OSError:
                    pass
        for reader in readers:
            reader.join(timeout=5)
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = usage.ru_utime + usage.ru_stime - cpu_before
        out_text = out.decode("utf-8", "replace")
        err_text = err.decode("utf-8", "replace")
        limit = case.get("timeout", TIME_LIMIT) * time_scale
        if code is None:
            return [f"no exit within {limit * WALL_FACTOR:g} s of wall-clock time (hang or unbounded work)"]
        copies = case.get("concurrent", 1)
        if cpu > limit * copies:
            failures.append(f"took {cpu:.2f} s of CPU ({secs:.2f} s wall), limit {limit:g} s")
        expected = case["exit"] if isinstance(case["exit"], list) else [case["exit"]]
        if "signal" in case:
            signum = getattr(signal, case["signal"])
            if sent_during is None:
                failures.append("the command ended before the signal could be sent (make it longer)")
            elif sent_during != case["when"]:
                failures.append(f"the signal arrived during the {sent_during}, not the {case['when']}")
            if code not in (-signum, 128 + signum):
                failures.append(f"exit status {code}, expected to end by {case['signal']} "
                                f"(shell status {128 + signum})")
            code_for_lines = None
        else:
            if code < 0:
                failures.append(f"killed by signal {-code} (crash)")
            elif code not in expected:
                failures.append(f"exit code {code}, expected {' or '.join(map(str, expected))}")
            code_for_lines = code
        if code_for_lines is not None:
            failures += check_error_line(err_text, code_for_lines, case)
        if SANITIZER.search(err_text):
            failures.append("sanitizer report on stderr")
        if NONFINITE.search(out_text) and not case.get("nonfinite_ok"):
            failures.append(f"NaN/Inf in stdout: {NONFINITE.search(out_text).group(0)!r}")
        after = snapshot(tmp)
        leftovers = [n for n in after if ".tmp." in n]
        if leftovers:
            failures.append(f"temporary files left behind: {sorted(leftovers)}")
        failed_run = code != 0
        # "kept": directories whose finished files may stay after a failure or a signal (reproduce
        # keeps the parts it completed, each written atomically); temporaries never may.
        kept = tuple(case.get("kept", []))
        left = sorted(n for n in after - before_names
                      if not any(n == k or n.startswith(k + os.sep) for k in kept))
        if failed_run and left:
            failures.append(f"files left behind on failure: {left}")
        for path in written_files(tmp, before_mtimes):
            with open(path, "rb") as f:
                text = f.read(64 << 20).decode("utf-8", "replace")
            if NONFINITE.search(text) and not case.get("nonfinite_ok"):
                failures.append(f"NaN/Inf in {os.path.relpath(path, tmp)}: {NONFINITE.search(text).group(0)!r}")
        for name, want in case.get("unchanged", {}).items():
            with open(os.path.join(tmp, name), "rb") as f:
                if f.read() != make_content(want):
                    failures.append(f"{name} was changed")
        for name in case.get("links_kept", []):
            if not os.path.islink(os.path.join(tmp, name)):
                failures.append(f"{name} is no longer a symbolic link")
        for name in map(make_text, case.get("present", [])):
            if not os.path.exists(os.path.join(tmp, name)):
                failures.append(f"{name} missing after exit {code}")
        if "same_as" in case:
            ref = subprocess.run([obstab] + case["same_as"], cwd=tmp, capture_output=True,
                                 stdin=subprocess.DEVNULL, timeout=limit * WALL_FACTOR)
            for name in map(make_text, case.get("present", [])):
                path = os.path.join(tmp, name)
                if os.path.isfile(path):
                    with open(path, "rb") as f:
                        if f.read() != ref.stdout:
                            failures.append(f"{name} is not byte for byte the output of obstab "
                                            + " ".join(case["same_as"]))
            for name in case.get("fifos", {}):
                if fifo_data.get(name) != ref.stdout:
                    failures.append(f"the reader of FIFO {name} did not receive the whole output "
                                    f"({len(fifo_data.get(name) or b'')} of {len(ref.stdout)} bytes)")
        if failures:
            failures.append(f"exit {code} in {secs:.2f} s ({cpu:.2f} s CPU); stdout: {out_text[:200]!r}")
            failures.append(f"stderr: {err_text[:400]!r}")
        case["_observed"] = code
    return failures


# --------------------------------------------------------------------------- generating the cases

def parse_rule(rule):
    """'> 0 and <= 0.01' -> [('>', 0.0), ('<=', 0.01)]; '' -> []; 'a|b' -> None (a choice)."""
    if not rule:
        return []
    clauses = []
    for part in rule.split(" and "):
        m = re.fullmatch(r"\s*(>=|<=|>|<)\s*(\S+)\s*", part)
        if not m:
            return None
        clauses.append((m.group(1), float(m.group(2))))
    return clauses


def satisfies(value, clauses):
    ops = {">": lambda a, b: a > b, ">=": lambda a, b: a >= b,
           "<": lambda a, b: a < b, "<=": lambda a, b: a <= b}
    return all(ops[op](value, bound) for op, bound in clauses)


def command_for_key(data, key):
    best = None
    for prefix, args in data["key_commands"]:
        if key.startswith(prefix) and (best is None or len(prefix) > len(best[0])):
            best = (prefix, args)
    return best[1] if best else ["report"]


def value_expectation(data, kind, key_type, rule, value):
    """(exit codes, whether the message must echo the value) of a value for a key or option.

    Malformed, non-finite and out-of-rule values are bad input (exit 2, the message names the key
    or option and the value as typed). Values the rule accepts are run; whether such a value is
    physically meaningful (1e308 ohms) is not decided by the rule, so any of 0 (a finite result),
    1 (a computation failure naming the inputs) or 2 (refused up front naming the key) is
    accepted unless cases.json pins the outcome.
    """
    classes = data["value_classes"]
    if value in classes["malformed"] or value in classes.get(f"malformed_{key_type}", []):
        return [2]
    if key_type in ("boolean", "enum", "choice"):
        return None  # decided by the caller
    try:
        number = float(value)
    except ValueError:
        return [2]
    if not math.isfinite(number):
        return [2]
    if key_type in ("integer", "INT"):
        if number != int(number) or "." in value or "e" in value.lower():
            return [2]
        number = int(value)
        # Integer keys are ints (refused outside); options are int or 64-bit (e.g. --seed).
        if not (-2**31 <= number < 2**31 if kind == "key" else -2**63 <= number < 2**63):
            return [2]
        if kind == "option" and not -2**31 <= number < 2**31:
            return [0, 1, 2]
    clauses = parse_rule(rule)
    if clauses is not None and not satisfies(number, clauses):
        return [2]
    return [0, 1, 2]


def key_cases(obstab, data):
    keys = json.loads(subprocess.run([obstab, "keys", "--format", "json"], capture_output=True,
                                     check=True).stdout)
    cases = []
    classes = data["value_classes"]
    for i, key in enumerate(keys["key"]):
        key_type, rule = keys["type"][i], keys["rule"][i]
        family = "set." + key.split(".")[0]
        command = command_for_key(data, key)
        if key_type == "double":
            values = classes["double"] + classes["malformed"]
        elif key_type == "integer":
            values = classes["integer"] + classes["malformed"] + classes["malformed_integer"]
        elif key_type == "boolean":
            values = classes["boolean_good"] + classes["boolean_bad"]
        elif key_type == "enum":
            values = rule.split("|") + classes["enum_bad"]
        else:
            values = classes["malformed"]
        for value in values:
            if key_type == "boolean":
                expected = [0] if value in classes["boolean_good"] else [2]
            elif key_type == "enum":
                expected = [0, 1, 2] if value in rule.split("|") else [2]
            else:
                expected = value_expectation(data, "key", key_type, rule, value)
            name = f"--set {key}={value}"
            cases.append({"family": family, "name": name, "args": ["--set", f"{key}={value}"] + command,
                          "exit": expected, "names": [key, value] if value else [key],
                          "names_1": [key]})
        # The same key through a --config file: a wrong TOML type, a non-finite and a negative
        # number (TOML's own nan/inf), and its first good value.
        section, _, leaf = key.rpartition(".")
        for label, toml_value, expected in file_values(key_type, rule, classes):
            text = f"[{section}]\n{leaf} = {toml_value}\n"
            cases.append({"family": "file", "name": f"--config {key} = {toml_value} ({label})",
                          "files": {"c.toml": text}, "args": ["--config", "c.toml"] + command,
                          "exit": expected, "names": ["c.toml", key], "names_1": [key]})
    return cases


def file_values(key_type, rule, classes):
    if key_type == "double":
        clauses = parse_rule(rule) or []
        return [("wrong type", '"1"', [2]), ("nan", "nan", [2]), ("inf", "-inf", [2]),
                ("negative", "-1.0", [2] if not satisfies(-1.0, clauses) else [0, 1, 2])]
    if key_type == "integer":
        clauses = parse_rule(rule) or []
        return [("wrong type", "1.5", [2]), ("out of int", "9223372036854775807", [2]),
                ("negative", "-1", [2] if not satisfies(-1, clauses) else [0, 1, 2])]
    if key_type == "boolean":
        return [("wrong type", '"true"', [2]), ("wrong type", "1", [2])]
    if key_type == "enum":
        return [("wrong type", "1", [2]), ("not a choice", '"nope"', [2])]
    return [("wrong type", "[]", [2])]


def walk_commands(obstab, data):
    """[(command words, help text)] for every command, from `obstab --help` down."""
    def subcommands(words):
        text = subprocess.run([obstab] + words + ["--help"], capture_output=True, text=True).stdout
        if "Subcommands:" not in text:
            return [(words, text)]
        found = []
        section = text.split("Subcommands:", 1)[1].split("\n\n", 1)[0]
        for line in section.splitlines():
            m = re.match(r"^  (\S+)\s", line)
            if m:
                found += subcommands(words + [m.group(1)])
        return found
    return subcommands([])


def parse_options(help_text):
    """[(option, type, choices)]: FLOAT / INT options and TEXT options with a {choice set}."""
    options = []
    section = help_text.split("Options:", 1)[1] if "Options:" in help_text else ""
    for line in section.splitlines():
        m = re.match(r"^  (?:-\w,)?(--[\w-]+) (FLOAT|INT|TEXT)(?::(\{[^}]*\}|FINITE))?", line)
        if not m:
            continue
        opt, typ, extra = m.group(1), m.group(2), m.group(3)
        choices = [c.strip() for c in extra[1:-1].split(",")] if extra and extra.startswith("{") else None
        options.append((opt, typ, choices))
    return options


def option_family(words):
    if words and words[0] in ("pmsm", "im"):
        return "options." + words[0]
    if words and words[0] in ("simulate", "validate"):
        return "options.sim"
    return "options.other"


def option_cases(obstab, data):
    cases = []
    classes = data["value_classes"]
    for words, help_text in walk_commands(obstab, data):
        label = " ".join(words)
        spec = data["commands"].get(label, {})
        if spec.get("skip"):
            continue
        base = spec.get("base", {})
        positional = spec.get("positional", [])
        for opt, typ, choices in parse_options(help_text):
            if opt in ("--format", "--out") or opt in spec.get("not_generated", []):
                continue
            if choices is not None:
                values = ["bogus", ""] + ([choices[0]] if typ != "INT" else ["0"])
            elif typ == "FLOAT":
                values = classes["option_double"]
            elif typ == "INT":
                values = classes["option_integer"]
            else:
                continue
            exclusive = next((g for g in data["exclusive_options"] if opt in g), [opt])
            args = words + positional
            for o, v in base.items():
                if o not in exclusive:
                    args = args + [o, v]
            for value in values:
                if choices is not None:
                    expected = [0, 1, 2] if value in choices else [2]
                else:
                    expected = value_expectation(data, "option", typ, "", value)
                cases.append({"family": option_family(words), "name": f"{label} {opt} {value!r}",
                              "args": args + [opt, value], "exit": expected,
                              "names": [opt, value] if value else [opt], "names_1": []})
    return cases


def hand_cases(data):
    cases = []
    for family in ("toml", "out", "signals", "options.other", "options.pmsm", "options.im", "options.sim"):
        for case in data.get("cases", {}).get(family, []):
            c = dict(case)
            c["family"] = family
            cases.append(c)
    return cases


def all_cases(obstab, data, expected_fail):
    cases = key_cases(obstab, data) + option_cases(obstab, data) + hand_cases(data)
    names = [c["name"] for c in cases]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise SystemExit(f"duplicate case names: {duplicates}")
    for c in cases:
        c["_generated_exit"] = c["exit"]
        if c["name"] in data.get("pinned", {}):
            c["exit"] = data["pinned"][c["name"]]
        if c["name"] in expected_fail:
            c["xfail"] = expected_fail[c["name"]]
    unknown = sorted(set(expected_fail) - set(names))
    if unknown:
        raise SystemExit(f"expected_fail.json names cases that do not exist: {unknown}")
    unknown = sorted(set(data.get("pinned", {})) - set(names))
    if unknown:
        raise SystemExit(f"cases.json pins cases that do not exist: {unknown}")
    return cases


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("obstab")
    parser.add_argument("data_dir")
    parser.add_argument("--family", action="append", default=[])
    parser.add_argument("--stride", type=int, default=1)
    parser.add_argument("--time-scale", type=float, default=1.0)
    parser.add_argument("--list", action="store_true")
    parser.add_argument("--observed")
    parser.add_argument("--no-signals", action="store_true")
    parser.add_argument("--update-pins", action="store_true",
                        help="write the exit code of every case that passed with an open expectation "
                             "(0, 1 or 2) into cases.json 'pinned' (review the diff)")
    a = parser.parse_args()
    obstab = os.path.abspath(a.obstab)
    with open(os.path.join(a.data_dir, "cases.json")) as f:
        data = json.load(f)
    with open(os.path.join(a.data_dir, "expected_fail.json")) as f:
        expected_fail = {k: v for k, v in json.load(f).items() if not k.startswith("//")}
    cases = all_cases(obstab, data, expected_fail)
    selected = []
    families = sorted({c["family"] for c in cases})
    for fam in families:
        if a.family and not any(fam == f or fam.startswith(f + ".") for f in a.family):
            continue
        if a.no_signals and fam == "signals":
            continue
        selected += [c for c in cases if c["family"] == fam][::a.stride]
    if a.list:
        for c in selected:
            print(f"{c['family']:14} exit {c['exit']}  {c['name']}")
        print(f"{len(selected)} cases of {len(cases)}")
        return 0
    failed = xfailed = xpassed = 0
    start = time.monotonic()
    observed = {}
    for c in selected:
        problems = run_case(obstab, c, a.time_scale)
        c["_passed"] = not problems
        observed[c["name"]] = c.get("_observed")
        if problems and "xfail" in c:
            xfailed += 1
            print(f"XFAIL {c['family']}: {c['name']}: {c['xfail']}")
        elif problems:
            failed += 1
            print(f"FAIL  {c['family']}: {c['name']}: obstab {' '.join(make_args(c['args'], '{dir}'))[:300]}")
            for p in problems:
                print(f"      {p}")
        elif "xfail" in c:
            xpassed += 1
            print(f"XPASS {c['family']}: {c['name']}: passes now; remove it from expected_fail.json")
    if a.observed:
        with open(a.observed, "w") as f:
            json.dump(observed, f, indent=1)
    if a.update_pins:
        pins = data.setdefault("pinned", {})
        for c in selected:
            if c.get("_passed") and isinstance(c.get("_generated_exit"), list) and len(c["_generated_exit"]) > 1:
                pins[c["name"]] = c["_observed"]
        data["pinned"] = dict(sorted(pins.items()))
        with open(os.path.join(a.data_dir, "cases.json"), "w") as f:
            json.dump(data, f, indent=1)
            f.write("\n")
    passed = len(selected) - failed - xfailed - xpassed
    print(f"{passed}/{len(selected)} cases passed, {xfailed} expected failures, {failed} failed, "
          f"{xpassed} unexpectedly passed, in {time.monotonic() - start:.1f} s")
    return 1 if failed or xpassed or not selected else 0


if __name__ == "__main__":
    sys.exit(main())
