#!/usr/bin/env python3
"""End-to-end test of the state-space export (`obstab pmsm ss`, `obstab im ss`) read by numpy,
scipy.io and scipy.signal.

Usage: state_space.py OBSTAB

For the papers' motors and the four non-paper motors, at several operating points:
- the JSON, .npz and .mat outputs of one model hold the same doubles bit for bit and the same
  state, input and output names;
- the model loaded into scipy.signal and closed with unit negative feedback (eig(A - B C), D = 0)
  has the closed-loop eigenvalues obstab reports at the same point (`pmsm poles` of [18], (38),
  (39); the closed-loop poles of `im bode --loop`) to 1e-9 of the spectral radius;
- the gain and phase margins and their crossover frequencies found here from L(j w) = C (j w I -
  A)^-1 B + D of the exported matrices (numpy, independently of obstab's margin code) equal those
  of `im bode --loop` to 1e-9.
"""
import json
import math
import os
import sys
import tempfile
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import data_formats  # noqa: E402  (numpy / scipy probe, motors, run())
from data_formats import IM_2K2, IM_30K, LARGE_SPMSM, SMALL_IPMSM, np, run, scipy, sets  # noqa: E402

import scipy.linalg  # noqa: E402
import scipy.optimize  # noqa: E402
import scipy.signal  # noqa: E402

PMSM_CASES = [  # (name, --set lines, loop, speed_pu, current_pu)
    ("Table I, speed", [], "speed", 0.5, 1.0),
    ("Table I, flux", [], "flux", 0.3, 1.0),
    ("Table I, flux, regenerating", [], "flux", -0.8, 0.5),
    ("Table I, resistance", [], "resistance", 0.05, 1.0),
    ("small IPMSM, speed", SMALL_IPMSM, "speed", -0.4, 0.7),
    ("small IPMSM, flux", SMALL_IPMSM, "flux", 1.2, 1.0),
    ("small IPMSM, resistance", SMALL_IPMSM, "resistance", -0.08, 1.0),
    ("large SPMSM, speed", LARGE_SPMSM, "speed", 0.2, 1.0),
    ("large SPMSM, flux", LARGE_SPMSM, "flux", 0.9, 0.3),
]
IM_CASES = [  # (name, --set lines, options of im ss / im bode)
    ("Table I, proposed, rated", [], ["--method", "proposed"]),
    ("Table I, conventional k = 1, 100 r/min, slip -10 (unstable closed loop)", [],
     ["--method", "conventional", "--k", "1", "--speed-rpm", "100", "--slip", "-10"]),
    ("2.2 kW, proposed, 300 r/min, slip 5", IM_2K2, ["--method", "proposed", "--speed-rpm", "300", "--slip", "5"]),
    ("30 kW, conventional k = 1.5, rated, slip 2", IM_30K,
     ["--method", "conventional", "--k", "1.5", "--slip", "2"]),
    ("30 kW, poles, -900 r/min", IM_30K, ["--method", "poles", "--speed-rpm", "-900"]),
]
W_MIN, W_MAX, BODE_POINTS = 0.1, 1e4, 400  # im bode's defaults
MARGIN_POINTS = max(2000, BODE_POINTS)  # core::margins' grid in im bode --loop


def export(obstab, args, d, failures, name):
    """The model in the three formats; (doc, A, B, C, D) from the npz, or None after a failure."""
    files = {"json": "m.json", "npy": "m.npz", "mat": "m.mat"}
    for fmt, out in files.items():
        r = run(obstab, args + ["--format", fmt, "--out", out], d)
        if r.returncode != 0:
            failures.append(f"{name} --format {fmt}: exit {r.returncode}: {r.stderr.decode()[-300:]}")
            return None
    with open(os.path.join(d, "m.json"), encoding="utf-8") as f:
        doc = json.load(f)
    keys = ("A", "B", "C", "D")
    names = ("state_names", "input_names", "output_names")
    with np.load(os.path.join(d, "m.npz"), allow_pickle=False) as z:
        if list(z.files) != list(keys + names):
            failures.append(f"{name}: npz members {z.files}")
            return None
        npz = {k: z[k] for k in z.files}
    mat = scipy.io.loadmat(os.path.join(d, "m.mat"), squeeze_me=False, chars_as_strings=True)
    for k in keys:
        j = np.array(doc[k], dtype=np.float64)
        for label, a in (("npz", npz[k]), ("mat", mat[k])):
            if a.dtype != np.float64 or a.shape != j.shape or a.tobytes() != j.tobytes():
                failures.append(f"{name}: {k} of the {label} differs from the JSON ({a.shape} vs {j.shape})")
    for k in names:
        as_npz = [str(x) for x in npz[k]]
        as_mat = [str(c[0]) for c in mat[k].reshape(-1)]
        if as_npz != doc[k] or as_mat != doc[k]:
            failures.append(f"{name}: {k}: json {doc[k]}, npz {as_npz}, mat {as_mat}")
    n = len(doc["state_names"])
    if npz["A"].shape != (n, n) or npz["B"].shape != (n, 1) or npz["C"].shape != (1, n) or npz["D"].shape != (1, 1):
        failures.append(f"{name}: shapes A {npz['A'].shape}, B {npz['B'].shape}, C {npz['C'].shape}")
        return None
    return doc, npz["A"], npz["B"], npz["C"], npz["D"]


def closed_loop_poles(A, B, C, D):
    """Poles of the model loaded into scipy.signal and closed with u = -y (D = 0 here): the
    eigenvalues of A - B C (StateSpace.poles would go through a polynomial, losing digits)."""
    sys_ = scipy.signal.StateSpace(A, B, C, D)
    if np.any(sys_.D != 0):
        raise AssertionError("D is not zero")
    return scipy.linalg.eigvals(sys_.A - sys_.B @ sys_.C)


def same_spectrum(got, want, tol):
    got, want = np.asarray(got), np.asarray(want)
    if got.shape != want.shape:
        return False
    return all(np.min(np.abs(want - g)) <= tol for g in got) and all(np.min(np.abs(got - w)) <= tol for w in want)


def loop_response(A, B, C, D, w):
    """L(j w) = C (j w I - A)^-1 B + D at one frequency."""
    n = A.shape[0]
    x = np.linalg.solve(1j * w * np.eye(n) - A, B[:, 0])
    return complex(C[0] @ x + D[0, 0])


def margins(L, w_min, w_max, points):
    """Gain and phase margins as docs/cli.md and core/margins.hpp define them, found here with
    brentq in log w: (gm_db, w_pc, pm_deg, w_gc), inf / None where there is no crossover."""
    lw = np.linspace(math.log(w_min), math.log(w_max), points)
    values = [L(math.exp(x)) for x in lw]
    mag = np.array([abs(v) for v in values])
    phase = np.unwrap(np.array([math.atan2(v.imag, v.real) for v in values]))
    gains = []  # (pm, w)
    for i in range(points - 1):
        a, b = mag[i] - 1.0, mag[i + 1] - 1.0
        if a == 0.0 or a * b < 0.0:
            x = lw[i] if a == 0.0 else scipy.optimize.brentq(lambda t: abs(L(math.exp(t))) - 1.0, lw[i], lw[i + 1],
                                                              xtol=1e-15, rtol=1e-15, maxiter=200)
            v = L(math.exp(x))
            pm = 180.0 + math.degrees(math.atan2(v.imag, v.real))
            if pm > 180.0:
                pm -= 360.0
            gains.append((pm, math.exp(x)))
    phases = []  # (gm, w)
    for i in range(points - 1):
        p0, p1 = phase[i], phase[i + 1]
        lo, hi = min(p0, p1), max(p0, p1)
        k = math.ceil((lo + math.pi) / (2 * math.pi))
        while -math.pi + 2 * math.pi * k <= hi:
            target = -math.pi + 2 * math.pi * k
            if lo < target <= hi or (lo <= target < hi):
                def f(t, p_ref=p0, target=target):
                    v = L(math.exp(t))
                    ph = math.atan2(v.imag, v.real)
                    ph += 2 * math.pi * round((p_ref - ph) / (2 * math.pi))  # continuous from the left end
                    return ph - target
                x = scipy.optimize.brentq(f, lw[i], lw[i + 1], xtol=1e-15, rtol=1e-15, maxiter=200)
                phases.append((-20.0 * math.log10(abs(L(math.exp(x)))), math.exp(x)))
            k += 1
    pm, w_gc = min(gains, key=lambda g: abs(g[0])) if gains else (math.inf, None)
    gm, w_pc = min(phases, key=lambda g: abs(g[0])) if phases else (math.inf, None)
    return gm, w_pc, pm, w_gc


def close(a, b, rel, abs_tol=0.0):
    if a is None or b is None:
        return a is None and b is None
    if math.isinf(a) or math.isinf(b):
        return a == b
    return abs(a - b) <= rel * max(abs(a), abs(b)) + abs_tol


def test_pmsm(obstab, failures):
    for name, motor, loop, speed, current in PMSM_CASES:
        with tempfile.TemporaryDirectory(prefix="obstab_ss_") as d:
            base = sets(motor) + ["pmsm"]
            point = ["--current", str(current)]
            got = export(obstab, base + ["ss", "--loop", loop, "--speed-pu", str(speed)] + point, d, failures, name)
            if got is None:
                continue
            doc, A, B, C, D = got
            if doc["loop"] != loop or doc["speed_pu"] != speed or doc["current_pu"] != current:
                failures.append(f"{name}: document says loop {doc['loop']}, speed {doc['speed_pu']}")
            model = ["--loop", "flux", "--model", "speed-only"] if loop == "speed" else ["--loop", loop]
            # a two-point grid starting exactly at the speed: its first point is the operating point
            r = run(obstab, base + ["poles"] + model + point + ["--speed-pu-min", str(speed), "--speed-pu-max",
                                                                 str(speed + 0.001), "--points", "2",
                                                                 "--format", "json"], d)
            if r.returncode != 0:
                failures.append(f"{name}: pmsm poles exit {r.returncode}: {r.stderr.decode()[-300:]}")
                continue
            poles = json.loads(r.stdout)
            if poles["speed_pu"][0] != speed:
                failures.append(f"{name}: pmsm poles grid starts at {poles['speed_pu'][0]}")
            want = np.array(poles["re"][0]) + 1j * np.array(poles["im"][0])
            cl = closed_loop_poles(A, B, C, D)
            if not same_spectrum(cl, want, 1e-9 * max(1.0, np.max(np.abs(want)))):
                failures.append(f"{name}: eig(A - B C) = {sorted(cl, key=lambda z: (z.real, z.imag))}, "
                                f"pmsm poles {sorted(want, key=lambda z: (z.real, z.imag))}")


def test_im(obstab, failures):
    for name, motor, options in IM_CASES:
        with tempfile.TemporaryDirectory(prefix="obstab_ss_") as d:
            base = sets(motor) + ["im"]
            got = export(obstab, base + ["ss"] + options, d, failures, name)
            if got is None:
                continue
            _, A, B, C, D = got
            r = run(obstab, base + ["bode", "--loop"] + options + ["--format", "json"], d)
            if r.returncode != 0:
                failures.append(f"{name}: im bode --loop exit {r.returncode}: {r.stderr.decode()[-300:]}")
                continue
            bode = json.loads(r.stdout)
            want = np.array([complex(p["re"], p["im"]) for p in bode["closed_loop_poles"]])
            cl = closed_loop_poles(A, B, C, D)
            if not same_spectrum(cl, want, 1e-9 * max(1.0, np.max(np.abs(want)))):
                failures.append(f"{name}: eig(A - B C) = {cl}, im bode --loop closed_loop_poles {want}")
            stable = bool(np.max(cl.real) < -1e-9 * max(1.0, np.max(np.abs(cl))))
            if stable != bode["closed_loop_stable"]:
                failures.append(f"{name}: closed loop stable {stable} here, {bode['closed_loop_stable']} in obstab")
            # scipy.signal's own frequency response of the exported model agrees with the direct
            # solve (it goes through poles and zeros: a looser 1e-6)
            w = np.array(bode["w_rad_s"])
            with warnings.catch_warnings():  # the polynomial form of a 5-state model is ill-conditioned
                warnings.simplefilter("ignore", scipy.signal.BadCoefficients)
                _, H = scipy.signal.freqresp(scipy.signal.StateSpace(A, B, C, D), w)
            direct = np.array([loop_response(A, B, C, D, x) for x in w])
            if not np.all(np.abs(H - direct) <= 1e-6 * np.abs(direct)):
                failures.append(f"{name}: scipy.signal.freqresp differs from C (jwI - A)^-1 B by "
                                f"{np.max(np.abs(H - direct) / np.abs(direct))} (relative)")
            want_re = np.array(bode["re"]) + 1j * np.array(bode["im"])
            if not np.all(np.abs(direct - want_re) <= 1e-9 * np.abs(want_re)):
                failures.append(f"{name}: L(jw) of the exported model differs from im bode --loop by "
                                f"{np.max(np.abs(direct - want_re) / np.abs(want_re))} (relative)")
            gm, w_pc, pm, w_gc = margins(lambda x: loop_response(A, B, C, D, x), W_MIN, W_MAX, MARGIN_POINTS)
            m = bode["margins"]
            inf = math.inf
            obs = (inf if m["gain_margin_db"] is None else m["gain_margin_db"], m["phase_crossover_w"],
                   inf if m["phase_margin_deg"] is None else m["phase_margin_deg"], m["gain_crossover_w"])
            ours = (gm, w_pc, pm, w_gc)
            labels = ("gain_margin_db", "phase_crossover_w", "phase_margin_deg", "gain_crossover_w")
            for label, a, b in zip(labels, ours, obs):
                # margins in dB and degrees: 1e-9 relative plus 1e-9 absolute (a margin near 0)
                if not close(a, b, 1e-9, 1e-9 if label.endswith(("db", "deg")) else 0.0):
                    failures.append(f"{name}: {label} {a} from the exported model, {b} from im bode --loop")
            if w_gc is None and w_pc is None:
                failures.append(f"{name}: no crossover at all (the case tests nothing of the margins)")


def main(argv):
    obstab = os.path.abspath(argv[1])
    failures = []
    test_pmsm(obstab, failures)
    test_im(obstab, failures)
    for f in failures:
        print("FAIL:", f)
    print(f"state_space: {len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
