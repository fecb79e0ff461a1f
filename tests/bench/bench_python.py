#!/usr/bin/env python3
"""The Python package against the C++ benchmark of the same locus.

Usage:
  bench_python.py BUILD_DIR [--rounds N]
      times obstab.pmsm.poles(config, points=2001) -- the (38) locus of paper 001 over -1 .. 1 p.u.,
      the case of BM_PoleLocus/flux38/2001 in bench_obstab.cpp -- from BUILD_DIR/python, and, when
      BUILD_DIR/tests/bench/obstab_bench exists (preset bench), that benchmark, in alternating
      rounds; prints the medians and their ratio (target: Python within 1.3x of C++).
  bench_python.py BUILD_DIR --quick
      one Python timing only (a sanity check; no C++ benchmark).

The Python call includes reading the configuration, the grid, the locus (the GIL released), the
damping columns and the result arrays (one copy: the computed buffers are handed to numpy). The
machines are shared: only ratios from one invocation count.
"""
import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path


def python_seconds(obstab, config, repeats=5):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        loc = obstab.pmsm.poles(config, points=2001)
        best = min(best, time.perf_counter() - t0)
    assert loc.poles.shape == (2001, 5)
    return best


def cpp_seconds(bench):
    r = subprocess.run([str(bench), "--benchmark_filter=^BM_PoleLocus/flux38/2001",
                        "--benchmark_format=json", "--benchmark_repetitions=3",
                        "--benchmark_report_aggregates_only=true"], capture_output=True, text=True, check=True)
    runs = json.loads(r.stdout)["benchmarks"]
    median = [b for b in runs if b.get("aggregate_name") == "median"][0]
    scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[median["time_unit"]]
    return median["real_time"] * scale


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("build_dir", type=Path)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    sys.path.insert(0, str(args.build_dir / "python"))
    import obstab

    config = obstab.Config.defaults()
    if args.quick:
        print(f"python obstab.pmsm.poles, 2001 points: {python_seconds(obstab, config, 3) * 1e3:.2f} ms")
        return
    bench = args.build_dir / "tests" / "bench" / "obstab_bench"
    py, cpp = [], []
    for _ in range(args.rounds):
        py.append(python_seconds(obstab, config))
        if bench.exists():
            cpp.append(cpp_seconds(bench))
    print(f"python obstab.pmsm.poles (2001 points): {statistics.median(py) * 1e3:.3f} ms (median of {len(py)})")
    if cpp:
        ratios = [p / c for p, c in zip(py, cpp)]
        print(f"C++ BM_PoleLocus/flux38/2001:          {statistics.median(cpp) * 1e3:.3f} ms")
        print(f"ratio python / C++: {statistics.median(ratios):.3f} (target <= 1.3)")
    else:
        print(f"{bench}: not built (preset bench); no C++ comparison")


if __name__ == "__main__":
    main()
