#!/usr/bin/env python3
"""obstab benchmarks against numpy, in one invocation.

Usage:
  run_bench.py BUILD_DIR [--quick] [--scan-points N] [--json FILE]
      runs BUILD_DIR/tests/bench/obstab_bench (Google Benchmark) and the numpy reference, prints
      obstab's speed as ratios, then the 10^7-point stability scan under /usr/bin/time -v.
  run_bench.py --check-only --obstab PATH
      only the correctness check of the numpy reference (a ctest test, ~1 s).

The numpy reference is the (38) closed loop of paper 001 (include/obstab/pmsm/linear_models.hpp)
assembled in Python from the effective configuration (`obstab config`): a Python loop that
assembles each matrix and calls numpy.linalg.eigvals, and numpy.linalg.eigvals on the stacked
array (which does not even include the assembly). Before timing anything the script checks that it
is the same matrix: numpy's A equals `obstab pmsm matrix` (1e-12 relative) and numpy's eigenvalues
equal `obstab pmsm poles --format csv` (1e-9 relative) at several speeds.

The machines are shared: absolute numbers are noisy; only ratios from one invocation count. The
ratios to numpy come from 7 rounds of [numpy loop, numpy batched, obstab's (38) locus and
eigenvalues-only benchmarks] back to back (numpy: fastest of 3 repeats per round; median of the
per-round ratios), all pinned to the CPU on which numpy runs fastest (probed first: the CPUs of a
VM need not be alike); the obstab benchmarks run with 5 repetitions in random interleaving
(medians), so that the ratios between them are not skewed by a slow spell that hits only some.
"""
import argparse
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import time

DEBIAN_PYTHON = "/usr/bin/python3"


def ensure_numpy():
    """Imports numpy, re-executing under Debian's python3 (python3-numpy) when this one lacks it."""
    try:
        import numpy  # noqa: F401
        return
    except ImportError:
        pass
    if os.path.realpath(sys.executable) != os.path.realpath(DEBIAN_PYTHON) and os.access(DEBIAN_PYTHON, os.X_OK):
        probe = subprocess.run([DEBIAN_PYTHON, "-c", "import numpy"], capture_output=True)
        if probe.returncode == 0:
            os.execv(DEBIAN_PYTHON, [DEBIAN_PYTHON] + sys.argv)
    sys.stderr.write(
        f"error: numpy is missing for {sys.executable} (and {DEBIAN_PYTHON} has none either): "
        "install python3-numpy (apt-get install python3-numpy, listed in .ci/packages.txt) and run "
        f"with {DEBIAN_PYTHON}\n")
    sys.exit(2)


ensure_numpy()
import numpy as np  # noqa: E402
import tomllib  # noqa: E402


# ---- the numpy reference: (38) of paper 001 --------------------------------------------------

class Flux38:
    """(38) at current magnitude current_pu (MTPA, torque sign +1) for the configuration `cfg`.

    Same closed form as src/pmsm/linear_models.cpp (open-loop blocks (37), gains (9), (26)/(35)),
    written the way a numpy user would, with 2x2 numpy arrays.
    """

    def __init__(self, cfg, current_pu=1.0, torque_sign=1):
        m, o = cfg["pmsm"], cfg["pmsm"]["observer"]
        self.R_s, self.L_d, self.L_q, self.psi_pm = m["R_s"], m["L_d"], m["L_q"], m["psi_pm"]
        self.w_B = 2.0 * math.pi * m["f_N"]
        I_B = math.sqrt(2.0) * m["I_N"]
        alpha_fo = o["alpha_fo_pu"] * self.w_B
        self.k_psi_prime = o["k_psi_pu"] * self.w_B * self.L_d
        self.scheduled = o["psi_schedule"] == "scheduled"
        self.w_delta = o["omega_delta_pu"] * self.w_B
        self.w_psi = o["omega_psi_pu"] * self.w_B
        self.k_p0 = 2.0 * alpha_fo * self.L_q / self.psi_pm  # (9)
        self.k_i0 = alpha_fo * alpha_fo * self.L_q / self.psi_pm
        # MTPA current [19] and flux (2)
        dL, I2 = self.L_d - self.L_q, (current_pu * I_B) ** 2
        i_d = 2.0 * dL * I2 / (self.psi_pm + math.sqrt(self.psi_pm ** 2 + 8.0 * dL * dL * I2))
        i_q = torque_sign * math.sqrt(max(0.0, I2 - i_d * i_d))
        self.i_s0 = np.array([i_d, i_q])
        self.psi_s0 = np.array([self.L_d * i_d + self.psi_pm, self.L_q * i_q])
        self.J = np.array([[0.0, -1.0], [1.0, 0.0]])
        self.L = np.diag([self.L_d, self.L_q])
        self.Linv = np.diag([1.0 / self.L_d, 1.0 / self.L_q])

    def k_psi0(self, w):
        if not self.scheduled:
            return self.k_psi_prime
        a = abs(w)
        g = 0.0 if a <= self.w_delta else (1.0 if a >= self.w_psi else (a - self.w_delta) / (self.w_psi - self.w_delta))
        return self.k_psi_prime * g

    def matrix(self, speed_pu):
        w = speed_pu * self.w_B
        if abs(w) <= self.w_B:
            d, o = abs(w) / self.w_B, w / self.w_B
        else:
            d, o = 1.0, math.copysign(1.0, w)
        lam = 2.0 * self.R_s * np.array([[d, -o], [o, d]])  # (7)
        M = self.R_s * np.eye(2) + lam
        J, L, Linv = self.J, self.L, self.Linv
        v_theta = J @ self.psi_s0 - L @ J @ self.i_s0
        e_d = np.array([1.0, 0.0])
        A_b = -(M + w * J @ L) @ Linv  # (37a)
        b_theta = M @ Linv @ v_theta
        b_psi = M @ Linv @ e_d
        C = Linv
        d_theta = -Linv @ v_theta
        d_psi = -Linv @ e_d
        k_p = np.array([0.0, self.k_p0])
        k_i = np.array([0.0, self.k_i0])
        k_psi = np.array([self.k_psi0(w), 0.0])
        A = np.zeros((5, 5))
        A[0:2, 0:2] = A_b
        A[0:2, 2] = b_theta
        A[0:2, 4] = b_psi
        A[2, 3] = 1.0  # (10)
        A[3, 0:2] = k_p @ C @ A_b + k_i @ C  # (33)
        A[3, 2] = k_p @ C @ b_theta + k_i @ d_theta
        A[3, 3] = k_p @ d_theta
        A[3, 4] = k_p @ C @ b_psi + k_i @ d_psi
        A[4, 0:2] = k_psi @ C  # (26)
        A[4, 2] = k_psi @ d_theta
        A[4, 4] = k_psi @ d_psi
        return A


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        sys.stderr.write(f"error: {' '.join(cmd)} exited {p.returncode}: {p.stderr.strip()}\n")
        sys.exit(1)
    return p.stdout


def check_reference(obstab):
    """The numpy assembly is (38) as obstab builds it; returns the configuration."""
    cfg = tomllib.loads(run([obstab, "config"]))
    ref = Flux38(cfg)
    worst_A = 0.0
    for w in (-1.0, -0.6, -0.13, 0.02, 0.3, 0.77, 1.0, 1.4):
        doc = json.loads(run([obstab, "pmsm", "matrix", "--loop", "flux", "--speed", repr(w)]))
        A_obstab = np.array(doc["A"])
        A_np = ref.matrix(w)
        err = np.max(np.abs(A_np - A_obstab)) / np.max(np.abs(A_obstab))
        worst_A = max(worst_A, err)
        # same closed form, different order of the floating-point operations
        if not err <= 1e-12:
            sys.stderr.write(f"error: numpy (38) differs from `obstab pmsm matrix` at speed {w}: {err:.3g} relative\n")
            sys.exit(1)
    # eigenvalues: 8 speeds on [-1, 1] (no zero speed, where (38) has a double zero eigenvalue
    # that any two solvers resolve only to ~sqrt(eps))
    out = run([obstab, "pmsm", "poles", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1",
               "--points", "8", "--format", "csv"])
    lines = out.strip().splitlines()
    col = {name: i for i, name in enumerate(lines[0].split(","))}  # by name: columns may be appended
    by_speed = {}
    for row in (line.split(",") for line in lines[1:]):
        by_speed.setdefault(float(row[col["speed_pu"]]), []).append(
            complex(float(row[col["re"]]), float(row[col["im"]])))
    worst_eig = 0.0
    for w, lam_obstab in by_speed.items():
        lam_np = list(np.linalg.eigvals(ref.matrix(w)))
        scale = max(abs(x) for x in lam_obstab)
        for x in lam_obstab:  # greedy unique nearest match
            k = min(range(len(lam_np)), key=lambda j: abs(lam_np[j] - x))
            err = abs(lam_np.pop(k) - x) / scale
            worst_eig = max(worst_eig, err)
            if not err <= 1e-9:
                sys.stderr.write(f"error: numpy eigenvalue differs from `obstab pmsm poles` at speed {w}: {err:.3g} relative\n")
                sys.exit(1)
    if len(by_speed) != 8:
        sys.stderr.write(f"error: expected 8 speeds from obstab pmsm poles, got {len(by_speed)}\n")
        sys.exit(1)
    print(f"numpy reference = obstab (38): matrices at 8 speeds to {worst_A:.2g} relative (<= 1e-12), "
          f"eigenvalues at 8 speeds to {worst_eig:.2g} relative (<= 1e-9)")
    return cfg


# ---- timing ---------------------------------------------------------------------------------

def numpy_timings(cfg, points, repeats):
    ref = Flux38(cfg)
    grid = np.linspace(-1.0, 1.0, points)
    loop, batched = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for w in grid:
            np.linalg.eigvals(ref.matrix(float(w)))
        loop.append(points / (time.perf_counter() - t0))
    stack = np.array([ref.matrix(float(w)) for w in grid])
    for _ in range(repeats):
        t0 = time.perf_counter()
        np.linalg.eigvals(stack)
        batched.append(points / (time.perf_counter() - t0))
    return loop, batched


def paired_numpy_rounds(bench, cfg, points, rounds, quick):
    """Rounds of [numpy loop, numpy batched, obstab's (38) locus and eigenvalues-only benchmarks],
    back to back, and the median over the rounds of each round's ratios: the two sides of every
    ratio are timed within about a second of each other, so that a slow spell of the shared
    machine hits both (numpy before and after one long obstab run gave 36x-45x for the same code)."""
    keys = ("BM_PoleLocus/flux38/2001/real_time", "BM_EigenvaluesOnly38/2001/real_time")
    loop, batched, r_loop, r_batched, r_eig = [], [], [], [], []
    # Both sides on one CPU, the one where numpy runs fastest: on the 2-CPU VMs here numpy ran 1.6x
    # slower on one CPU than on the other while obstab ran alike on both (taskset probes), so an
    # unpinned run compared whatever CPUs the scheduler picked.
    cpus = sorted(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else []
    best_cpu, probe = None, {}
    for cpu in cpus:
        os.sched_setaffinity(0, {cpu})
        probe[cpu] = statistics.median(numpy_timings(cfg, points, 3)[0])
    if probe:
        best_cpu = max(probe, key=probe.get)
        os.sched_setaffinity(0, {best_cpu})
    for _ in range(rounds):
        # 3 repeats each, the fastest: numpy's speed on these VMs drops by up to 1.6x at times
        # while obstab's does not, which would flatter obstab
        rl, rb = numpy_timings(cfg, points, 3)
        nl, nb = max(rl), max(rb)
        args = [bench, "--benchmark_format=json", "--benchmark_filter=^(BM_PoleLocus/flux38|BM_EigenvaluesOnly38)/",
                f"--benchmark_min_time={0.05 if quick else 0.3}"]
        got = {b["name"]: b["points_per_s"] for b in json.loads(run(args))["benchmarks"]}
        pl, eig = (got[k] for k in keys)
        loop.append(nl)
        batched.append(nb)
        r_loop.append(pl / nl)
        r_batched.append(pl / nb)
        r_eig.append(eig / nb)
    if cpus:
        os.sched_setaffinity(0, set(cpus))
    med = statistics.median
    return {"cpu": best_cpu, "numpy_loop_by_cpu": probe, "numpy_loop": loop, "numpy_batched": batched,
            "vs_loop": med(r_loop), "vs_batched": med(r_batched), "eig_vs_batched": med(r_eig)}


def run_obstab_bench(bench, quick):
    args = [bench, "--benchmark_format=json"]
    if quick:
        args.append("--benchmark_min_time=0.05")
    else:
        # repetitions of all benchmarks in random order, medians: on a shared machine a slow
        # minute then hits every benchmark alike instead of the few that ran in it (the ratios
        # between obstab's own benchmarks moved by 15 % between runs without interleaving)
        args += ["--benchmark_repetitions=5", "--benchmark_enable_random_interleaving=true",
                 "--benchmark_report_aggregates_only=true"]
    doc = json.loads(run(args))
    res = {}
    for b in doc["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        res[name] = b
    return res


def whole_process(obstab, cfg, points, rounds):
    """The user's wait: `obstab pmsm poles` for `points` speeds of (38) written as CSV to a file,
    the whole process (start, configuration, sweep, formatting, writing), against the numpy loop
    that assembles and solves the same points and writes nothing. Rounds of [numpy loop, obstab]
    back to back; numpy's fastest of 1 run and obstab's fastest of 3 per round; the median of the
    per-round ratios."""
    import tempfile
    ref = Flux38(cfg)
    grid = np.linspace(-1.0, 1.0, points)
    ratios, np_rates, ob_walls, size = [], [], [], 0
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "poles.csv")
        cmd = [obstab, "pmsm", "poles", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1",
               "--points", str(points), "--format", "csv", "--out", out]
        for _ in range(rounds):
            t0 = time.perf_counter()
            for w in grid:
                np.linalg.eigvals(ref.matrix(float(w)))
            t_np = time.perf_counter() - t0
            walls = []
            for _ in range(3):
                t0 = time.perf_counter()
                run(cmd)
                walls.append(time.perf_counter() - t0)
            size = os.path.getsize(out)
            ratios.append(t_np / min(walls))
            np_rates.append(points / t_np)
            ob_walls.append(min(walls))
    return {"ratio": statistics.median(ratios), "numpy_points_per_s": np_rates, "obstab_wall_s": ob_walls,
            "bytes": size, "command": " ".join(cmd[:-1] + ["FILE"])}


def locus_rss(obstab, points):
    """Maximum resident memory of a `points`-point (38) locus written as CSV (to /dev/null: the
    file's size would be about 480 bytes a point)."""
    time_bin = "/usr/bin/time"
    if not os.access(time_bin, os.X_OK):
        return None
    cmd = [obstab, "pmsm", "poles", "--loop", "flux", "--speed-min", "-1", "--speed-max", "1",
           "--points", str(points), "--format", "csv", "--out", "/dev/null"]
    p = subprocess.run([time_bin, "-v", *cmd], capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(f"error: {' '.join(cmd)} failed: {p.stderr.strip()}\n")
        sys.exit(1)
    rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1))
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([0-9:.]+)", p.stderr).group(1)
    return rss_kb, wall


def uptime():
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "(uptime not available)"


def scan_rss(scan, points, threads):
    time_bin = "/usr/bin/time"
    if not os.access(time_bin, os.X_OK):
        return None
    p = subprocess.run([time_bin, "-v", scan, str(points), str(threads)], capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(f"error: {scan} failed: {p.stderr.strip()}\n")
        sys.exit(1)
    rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr).group(1))
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): ([0-9:.]+)", p.stderr).group(1)
    summary = json.loads(p.stdout)
    return rss_kb, wall, summary


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("build_dir", nargs="?", help="build directory of preset bench (e.g. build/bench)")
    ap.add_argument("--obstab", help="the obstab executable (default BUILD_DIR/obstab)")
    ap.add_argument("--check-only", action="store_true", help="only check the numpy reference")
    ap.add_argument("--quick", action="store_true", help="short benchmark runs (smoke test)")
    ap.add_argument("--points", type=int, default=2001, help="speed points of the numpy sweeps")
    ap.add_argument("--scan-points", type=int, default=10_000_000, help="points of the memory scan (0: skip)")
    ap.add_argument("--process-points", type=int, default=200001,
                    help="points of the whole-process CSV run against the numpy loop (0: skip)")
    ap.add_argument("--locus-rss-points", type=int, default=10_000_000,
                    help="points of the locus whose resident memory is measured (0: skip)")
    ap.add_argument("--json", help="write all figures to this JSON file")
    a = ap.parse_args()
    obstab = a.obstab or (os.path.join(a.build_dir, "obstab") if a.build_dir else None)
    if not obstab or not os.access(obstab, os.X_OK):
        ap.error("give BUILD_DIR (with BUILD_DIR/obstab) or --obstab PATH")
    cfg = check_reference(obstab)
    if a.check_only:
        return 0
    if not a.build_dir:
        ap.error("BUILD_DIR is required for the benchmarks")
    bench = os.path.join(a.build_dir, "tests", "bench", "obstab_bench")
    scan = os.path.join(a.build_dir, "tests", "bench", "obstab_scan_summary")
    for p in (bench, scan):
        if not os.access(p, os.X_OK):
            ap.error(f"{p} not found: configure with OBSTAB_BUILD_BENCH=ON (cmake --preset bench) and build it")
    load_before = uptime()
    print(f"machine: {os.cpu_count()} CPUs; {load_before}")
    paired = paired_numpy_rounds(bench, cfg, a.points, 2 if a.quick else 7, a.quick)
    if paired["cpu"] is not None:
        by_cpu = ", ".join(f"CPU {c} {r:,.0f}" for c, r in sorted(paired["numpy_loop_by_cpu"].items()))
        print(f"numpy ratios: numpy and obstab pinned to CPU {paired['cpu']} (numpy loop points/s: {by_cpu})")
    res = run_obstab_bench(bench, a.quick)
    process = whole_process(obstab, cfg, a.process_points, 2 if a.quick else 3) if a.process_points > 0 else None
    load_after = uptime()
    np_loop, np_batched = paired["numpy_loop"], paired["numpy_batched"]
    nl, nb = statistics.median(np_loop), statistics.median(np_batched)

    def rate(name, counter="points_per_s"):
        return res[name][counter]

    def wall_ms(name):
        b = res[name]
        return b["real_time"] * {"ms": 1.0, "us": 1e-3, "ns": 1e-6, "s": 1e3}[b["time_unit"]]

    pl38 = rate("BM_PoleLocus/flux38/2001/real_time")
    pl39 = rate("BM_PoleLocus/resistance39/2001/real_time")
    dyn38 = rate("BM_PoleLocusDynamic/flux38/2001/real_time")
    scan38 = rate("BM_StabilityScan/flux38/2001/1/real_time")
    scan39 = rate("BM_StabilityScan/resistance39/2001/1/real_time")
    long1 = rate("BM_StabilityScan/flux38/200001/1/real_time")
    long2 = rate("BM_StabilityScan/flux38/200001/2/real_time")
    iv38 = rate("BM_UnstableIntervals/flux38/2001/real_time")
    iv39 = rate("BM_UnstableIntervals/resistance39/2001/real_time")
    map1 = rate("BM_SpeedCurrentMap/1/real_time")
    map2 = rate("BM_SpeedCurrentMap/2/real_time")
    g22 = rate("BM_G22Response/10000/real_time", "freq_points_per_s")
    tune_ms = wall_ms("BM_FluxTuning201/iterations:3/real_time")
    tune_evals = res["BM_FluxTuning201/iterations:3/real_time"]["evaluations"]
    sim_ra1 = rate("BM_PmsmResistanceAdaptation/1/iterations:2/real_time", "sim_s_per_wall_s")
    sim_ra10 = rate("BM_PmsmResistanceAdaptation/10/iterations:2/real_time", "sim_s_per_wall_s")
    sim_im = rate("BM_ImScenario/iterations:2/real_time", "sim_s_per_wall_s")
    rh_share = res["BM_StabilityScan/flux38/2001/1/real_time"]["routh_hurwitz_share"]
    csv_mb_s = res["BM_CsvWrite/200000/real_time"]["bytes_per_second"] / 1e6

    rows = [
        ("(38) pole locus, 2001 points, 1 thread", f"{pl38:,.0f} points/s", "", ""),
        ("  vs numpy loop (assemble + eigvals), paired rounds", f"{paired['vs_loop']:.1f}x", ">= 40x",
         paired["vs_loop"] >= 40),
        ("  vs numpy batched eigvals (no assembly), paired", f"{paired['vs_batched']:.2f}x", ">= 3x",
         paired["vs_batched"] >= 3),
        ("  obstab eigenvalues only vs numpy batched, paired", f"{paired['eig_vs_batched']:.2f}x", "", ""),
        ("  fixed-size path vs dynamic-size std::function path", f"{pl38 / dyn38:.2f}x", "", ""),
        ("(39) pole locus, 2001 points, 1 thread", f"{pl39:,.0f} points/s", "", ""),
        ("(38) stability-only scan (Routh-Hurwitz), 2001 points", f"{scan38:,.0f} points/s", "", ""),
        ("  vs obstab (38) pole locus", f"{scan38 / pl38:.2f}x", ">= 5x", scan38 / pl38 >= 5),
        (f"  share of verdicts by Routh-Hurwitz", f"{100 * rh_share:.1f} %", "", ""),
        ("(39) stability-only scan, 2001 points", f"{scan39:,.0f} points/s", "", ""),
        ("  vs obstab (39) pole locus", f"{scan39 / pl39:.2f}x", ">= 5x", scan39 / pl39 >= 5),
        ("(38) unstable intervals (eigenvalues + bisection), 2001", f"{iv38:,.0f} points/s", "", ""),
        ("(39) unstable intervals (eigenvalues + bisection), 2001", f"{iv39:,.0f} points/s", "", ""),
        ("(38) long scan 200001 points, 2 threads vs 1", f"{long2 / long1:.2f}x", ">= 1.8x", long2 / long1 >= 1.8),
        ("(38) speed x current map 401x16, 1 thread", f"{map1:,.0f} points/s", "", ""),
        ("  2 threads vs 1", f"{map2 / map1:.2f}x", ">= 1.8x", map2 / map1 >= 1.8),
        ("G'22 frequency response (closed form (9))", f"{g22:,.0f} freq points/s", "", ""),
        (f"flux-loop tuning, 201 speeds ({tune_evals:.0f} evaluations)", f"{tune_ms / 1e3:.3f} s wall", "< 5 s", tune_ms < 5000),
        ("PMSM resistance-adaptation sim, record every sample", f"{sim_ra1:.0f} sim s/wall s", ">= 200", sim_ra1 >= 200),
        ("PMSM resistance-adaptation sim, record every 10th", f"{sim_ra10:.0f} sim s/wall s", ">= 200", sim_ra10 >= 200),
        ("IM motoring-1800 scenario", f"{sim_im:.0f} sim s/wall s", ">= 200", sim_im >= 200),
        ("CSV formatting (streamed table writer, 7 columns)", f"{csv_mb_s:,.0f} MB/s", ">= 200", csv_mb_s >= 200),
        ("numpy loop (reference)", f"{nl:,.0f} points/s", "", ""),
        ("numpy batched eigvals (reference)", f"{nb:,.0f} points/s", "", ""),
    ]
    figures = {"load_before": load_before, "load_after": load_after, "numpy_loop_points_per_s": np_loop,
               "numpy_batched_points_per_s": np_batched, "rows": [[r[0], r[1], r[2], str(r[3])] for r in rows]}
    if process is not None:
        rows.append((f"(38) locus {a.process_points} points to CSV, whole process, vs numpy loop",
                     f"{process['ratio']:.1f}x", ">= 20x", process["ratio"] >= 20))
        rows.append(("  obstab whole process (fastest of 3, per round)",
                     ", ".join(f"{w:.3f} s" for w in process["obstab_wall_s"]) +
                     f"; {process['bytes'] / 1e6:.0f} MB", "", ""))
        figures["process"] = process
    if a.locus_rss_points > 0:
        got = locus_rss(obstab, a.locus_rss_points)
        if got is not None:
            rss_kb, wall = got
            rows.append((f"(38) locus {a.locus_rss_points:.0e} points to CSV (/dev/null), whole process",
                         f"{rss_kb / 1024:.1f} MB RSS, {wall} wall", "< 100 MB", rss_kb < 100 * 1024))
            figures["locus_rss"] = {"rss_kb": rss_kb, "wall": wall}
    if a.scan_points > 0:
        got = scan_rss(scan, a.scan_points, 2)
        if got is None:
            rows.append((f"{a.scan_points:.0e}-point scan RSS", "/usr/bin/time missing", "< 50 MB", ""))
        else:
            rss_kb, wall, summary = got
            rows.append((f"(38) {a.scan_points:.0e}-point stability scan, summary output, 2 threads",
                         f"{rss_kb / 1024:.1f} MB RSS, {wall} wall", "< 50 MB", rss_kb < 50 * 1024))
            figures["scan"] = {"rss_kb": rss_kb, "wall": wall, "summary": summary}
    width = max(len(r[0]) for r in rows)
    print(f"\n{'benchmark':<{width}}  {'measured':>24}  {'target':>8}  ok")
    for name, value, target, ok in rows:
        mark = "" if ok == "" else ("yes" if ok else "NO")
        print(f"{name:<{width}}  {value:>24}  {target:>8}  {mark}")
    print(f"\nload before: {load_before}\nload after:  {load_after}")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(figures, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
