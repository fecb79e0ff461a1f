#!/usr/bin/env python3
"""End-to-end tests of the obstab command's data outputs that need a real process or numpy.

Usage: data_formats.py OBSTAB

- --format npy and --format mat read back with numpy and scipy.io equal the CSV of the same run
  bit for bit (every double, integer and string of every column), for several commands and the
  non-paper motors, including nullable columns (empty CSV field = NaN);
- a binary format is not written to a terminal (exit 2, one error line);
- Ctrl-C (SIGINT) during a long streamed sweep ends the process promptly by the signal (exit
  status 130 in a shell) and leaves no file, neither the target nor a temporary.
"""
import csv
import math
import os
import pty
import signal
import struct
import subprocess
import sys
import tempfile
import time

DEBIAN_PYTHON = "/usr/bin/python3"


def ensure_numpy_scipy():
    """Imports numpy and scipy, re-executing under Debian's python3 (python3-numpy, python3-scipy)
    when this interpreter lacks them."""
    try:
        import numpy  # noqa: F401
        import scipy.io  # noqa: F401
        return
    except ImportError:
        pass
    if os.path.realpath(sys.executable) != os.path.realpath(DEBIAN_PYTHON) and os.access(DEBIAN_PYTHON, os.X_OK):
        probe = subprocess.run([DEBIAN_PYTHON, "-c", "import numpy, scipy.io"], capture_output=True)
        if probe.returncode == 0:
            os.execv(DEBIAN_PYTHON, [DEBIAN_PYTHON] + sys.argv)
    sys.stderr.write(f"error: numpy or scipy is missing for {sys.executable} (and {DEBIAN_PYTHON}): install "
                     "python3-numpy and python3-scipy (listed in .ci/packages.txt)\n")
    sys.exit(2)


ensure_numpy_scipy()
import numpy as np  # noqa: E402
import scipy.io  # noqa: E402

SMALL_IPMSM = ["pmsm.R_s=1.2", "pmsm.L_d=0.020", "pmsm.L_q=0.045", "pmsm.psi_pm=0.38", "pmsm.pole_pairs=4",
               "pmsm.J=0.005", "pmsm.U_N=400", "pmsm.I_N=5", "pmsm.f_N=100", "pmsm.T_N=16"]
LARGE_SPMSM = ["pmsm.R_s=0.05", "pmsm.L_d=0.002", "pmsm.L_q=0.002", "pmsm.psi_pm=0.9", "pmsm.pole_pairs=5",
               "pmsm.J=0.5", "pmsm.U_N=400", "pmsm.I_N=90", "pmsm.f_N=50", "pmsm.T_N=300"]
IM_2K2 = ["im.U_N=400", "im.f_N=50", "im.rated_rpm=1430", "im.R_s=3.0", "im.R_r=2.2", "im.L_m=0.40",
          "im.L_s=0.412", "im.L_r=0.412", "im.poles=4", "im.I_N=4.8", "im.P_N=2200"]
IM_30K = ["im.U_N=400", "im.f_N=50", "im.rated_rpm=1475", "im.poles=4", "im.R_s=0.10", "im.R_r=0.07",
          "im.L_m=0.030", "im.L_s=0.0312", "im.L_r=0.0312", "im.I_N=55", "im.P_N=30000"]


def sets(keys):
    out = []
    for k in keys:
        out += ["--set", k]
    return out


CASES = [
    ("pmsm poles, small IPMSM, (39)", sets(SMALL_IPMSM) + ["pmsm", "poles", "--loop", "resistance", "--points", "301"]),
    ("pmsm poles, large SPMSM", sets(LARGE_SPMSM) + ["pmsm", "poles", "--points", "257"]),
    ("pmsm map, small IPMSM", sets(SMALL_IPMSM) + ["pmsm", "map", "--speed-points", "21", "--current-points", "5"]),
    ("im poles, 2.2 kW", sets(IM_2K2) + ["im", "poles", "--method", "proposed", "--points", "37"]),
    ("im bode --loop, 30 kW (nullable margins)", sets(IM_30K) + ["im", "bode", "--loop", "--method", "conventional",
                                                                "--k", "1", "--speed-rpm", "100", "--slip", "-10"]),
    ("im critical, 30 kW", sets(IM_30K) + ["im", "critical", "--method", "conventional", "--points", "11"]),
    ("simulate pmsm", ["simulate", "pmsm", "--scenario", "flux-adaptation", "--t-end", "0.05"]),
    ("keys (strings)", ["keys"]),
]


def run(obstab, args, cwd, **kw):
    return subprocess.run([obstab, "--quiet"] + args, cwd=cwd, capture_output=True, timeout=120, **kw)


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def same_double(text, value):
    """The CSV field and the binary double are the same double, bit for bit (empty field = NaN)."""
    if text == "":
        return math.isnan(value)
    x = float(text)
    return struct.pack("<d", x) == struct.pack("<d", float(value))


def compare(name, header, rows, columns, failures):
    """columns: {name: (kind, list of values)}, kind 'f' double, 'i' integer, 's' string."""
    if list(columns) != header:
        failures.append(f"{name}: columns {list(columns)} != CSV header {header}")
        return
    for j, col in enumerate(header):
        kind, values = columns[col]
        if len(values) != len(rows):
            failures.append(f"{name}: column {col}: {len(values)} values, CSV has {len(rows)} rows")
            continue
        for i, row in enumerate(rows):
            text, v = row[j], values[i]
            ok = same_double(text, v) if kind == "f" else (int(text) == int(v) if kind == "i" else text == v)
            if not ok:
                failures.append(f"{name}: column {col} row {i}: CSV {text!r} vs binary {v!r}")
                break


def npz_columns(path):
    out = {}
    with np.load(path, allow_pickle=False) as z:
        for key in z.files:  # in the archive's order = column order
            a = z[key]
            kind = "f" if a.dtype == np.float64 else ("i" if a.dtype == np.int64 else "s")
            if kind == "s" and a.dtype.kind != "U":
                raise AssertionError(f"{key}: unexpected dtype {a.dtype}")
            out[key] = (kind, [str(x) for x in a] if kind == "s" else list(a))
    return out


def mat_columns(path, header):
    m = scipy.io.loadmat(path, squeeze_me=False, chars_as_strings=True)
    out = {}
    for key in header:
        a = m[key]
        if a.dtype == object:  # cell array of char
            values = [str(c[0]) if c.size else "" for c in a.reshape(-1)]
            out[key] = ("s", values)
        elif a.dtype == np.int64:
            out[key] = ("i", list(a.reshape(-1)))
        else:
            if a.dtype != np.float64:
                raise AssertionError(f"{key}: unexpected MAT class {a.dtype}")
            out[key] = ("f", list(a.reshape(-1)))
        if a.size and a.shape[1] != 1:
            raise AssertionError(f"{key}: shape {a.shape}, expected n x 1")
    return out


def test_formats(obstab, failures):
    for name, args in CASES:
        with tempfile.TemporaryDirectory(prefix="obstab_formats_") as d:
            results = {}
            for fmt, out in (("csv", "t.csv"), ("npy", "t.npz"), ("mat", "t.mat")):
                r = run(obstab, args + ["--format", fmt, "--out", out], d)
                results[fmt] = r
                if r.returncode != 0:
                    failures.append(f"{name} --format {fmt}: exit {r.returncode}: {r.stderr.decode()[-300:]}")
            if any(r.returncode for r in results.values()):
                continue
            header, rows = read_csv(os.path.join(d, "t.csv"))
            if not rows:
                failures.append(f"{name}: empty CSV")
                continue
            try:
                compare(name + " npz", header, rows, npz_columns(os.path.join(d, "t.npz")), failures)
                compare(name + " mat", header, rows, mat_columns(os.path.join(d, "t.mat"), header), failures)
            except Exception as e:  # noqa: BLE001 - any reading failure is a test failure
                failures.append(f"{name}: reading back failed: {e!r}")
            with open(os.path.join(d, "t.mat"), "rb") as f:
                if not f.read(116).startswith(b"MATLAB 5.0 MAT-file"):
                    failures.append(f"{name}: t.mat is not a MAT version 5 file")
            if sorted(os.listdir(d)) != ["t.csv", "t.mat", "t.npz"]:
                failures.append(f"{name}: files left: {sorted(os.listdir(d))}")


def test_terminal(obstab, failures):
    master, slave = pty.openpty()
    try:
        r = subprocess.run([obstab, "keys", "--format", "npy"], stdout=slave, stderr=subprocess.PIPE, timeout=60)
    finally:
        os.close(slave)
        os.close(master)
    lines = r.stderr.decode().splitlines()
    if r.returncode != 2 or len(lines) != 1 or not lines[0].startswith("error: --format npy"):
        failures.append(f"binary output to a terminal: exit {r.returncode}, stderr {lines}")


def test_interrupt(obstab, failures):
    with tempfile.TemporaryDirectory(prefix="obstab_sigint_") as d:
        # about 20 s of computation at 10^6 points/s: interrupted well before the end
        p = subprocess.Popen([obstab, "--quiet", "pmsm", "poles", "--points", "20000001", "--out", "p.csv"], cwd=d,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        time.sleep(1.0)
        # the streamed rows are in the temporary by now (a regular file appears only when complete)
        if os.path.exists(os.path.join(d, "p.csv")):
            failures.append("SIGINT: p.csv exists before the sweep ended")
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
            failures.append("SIGINT: the process did not end within 5 s")
            return
        elapsed = time.monotonic() - t0
        if p.returncode != -signal.SIGINT:
            failures.append(f"SIGINT: returncode {p.returncode}, expected death by SIGINT (shell status 130)")
        if elapsed > 2.0:
            failures.append(f"SIGINT: took {elapsed:.1f} s to end")
        left = os.listdir(d)
        if left:
            failures.append(f"SIGINT: files left behind: {left}")
        # the same through a shell, which reports the status as 130
        sh = subprocess.Popen(["/bin/sh", "-c", f"exec '{obstab}' --quiet pmsm poles --points 20000001 --out q.csv"],
                              cwd=d, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(0.5)
        sh.send_signal(signal.SIGINT)
        sh.wait(timeout=10)
        status = sh.returncode if sh.returncode >= 0 else 128 - sh.returncode
        if status != 130:
            failures.append(f"SIGINT through sh: status {status}, expected 130")
        if os.listdir(d):
            failures.append(f"SIGINT through sh: files left behind: {os.listdir(d)}")


def main(argv):
    obstab = os.path.abspath(argv[1])
    failures = []
    test_formats(obstab, failures)
    test_terminal(obstab, failures)
    test_interrupt(obstab, failures)
    for f in failures:
        print("FAIL:", f)
    print(f"data_formats: {len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
