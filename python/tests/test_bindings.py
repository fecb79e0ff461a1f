"""Every binding of the obstab package against the obstab program's output of the same case: the
same library path, hence the same numbers bit for bit (JSON numbers read back exactly)."""

import numpy as np
import pytest

import obstab
from conftest import IM_2K2, IM_30K, LARGE_SPMSM, SMALL_IPMSM, cli_json, config_of


def nulls(values):
    """JSON null (a non-finite value written as none) -> NaN."""
    return np.array([np.nan if v is None else v for v in values], dtype=float)


@pytest.mark.parametrize("keys", [{}, SMALL_IPMSM, LARGE_SPMSM], ids=["paper", "small_ipmsm", "large_spmsm"])
def test_pmsm_poles_equal_the_program(keys):
    ref = cli_json(["pmsm", "poles", "--points", "41", "--current", "0.7"], keys)
    loc = obstab.pmsm.poles(config_of(keys), points=41, current=0.7)
    assert loc.poles.dtype == np.complex128 and loc.poles.shape == (41, 5)
    assert loc.branch.dtype == np.int64
    assert np.array_equal(loc.speed_pu, ref["speed_pu"])
    assert np.array_equal(loc.speed_rpm, ref["speed_rpm"])
    assert np.array_equal(loc.poles.real, ref["re"]) and np.array_equal(loc.poles.imag, ref["im"])
    assert np.array_equal(loc.zeta, ref["zeta"]) and np.array_equal(loc.wn_rad_s, ref["wn_rad_s"])
    assert np.array_equal(np.broadcast_to(loc.branch, loc.poles.shape), ref["branch"])


def test_pmsm_poles_resistance_loop_and_custom_grid():
    keys = SMALL_IPMSM
    ref = cli_json(["pmsm", "poles", "--loop", "resistance", "--points", "11"], keys)
    c = config_of(keys)
    loc = obstab.pmsm.poles(c, loop="resistance", points=11)
    assert loc.poles.shape == (11, 6)
    assert np.array_equal(loc.poles.real, ref["re"]) and np.array_equal(loc.poles.imag, ref["im"])
    # the same grid given as an array gives the same locus
    again = obstab.pmsm.poles(c, loop="resistance", speed_pu=loc.speed_pu)
    assert np.array_equal(again.poles, loc.poles)


def test_pmsm_poles_columns_are_the_programs_csv_rows():
    loc = obstab.pmsm.poles(obstab.Config.defaults(), points=3)
    cols = loc.to_columns()
    assert list(cols) == ["speed_pu", "branch", "re", "im", "zeta", "wn_rad_s", "speed_rpm"]
    assert cols["branch"].tolist() == [0, 1, 2, 3, 4] * 3
    assert cols["re"][5] == loc.poles[1, 0].real  # row 5 = second speed, branch 0


@pytest.mark.parametrize("keys,loop", [({}, "flux"), (SMALL_IPMSM, "flux"), ({}, "resistance")])
def test_pmsm_stability_equals_the_program(keys, loop):
    ref = cli_json(["pmsm", "stability", "--loop", loop, "--points", "201"], keys)
    r = obstab.pmsm.stability(config_of(keys), loop=loop, points=201)
    assert np.array_equal(r.unstable.reshape(-1, 2), np.array(ref["unstable"], dtype=float).reshape(-1, 2))
    assert np.array_equal(r.marginal.reshape(-1, 2), np.array(ref["marginal"], dtype=float).reshape(-1, 2))
    assert r.max_real_part == ref["max_real_part"] and r.speed_pu_at_max == ref["speed_pu_at_max"]
    assert "undetermined" not in ref and len(r.undetermined) == 0


def test_pmsm_stability_paper_flux_loop_has_its_unstable_interval():
    # paper 001, Fig. 5 with constant k_psi: (38) is unstable in a low-speed regenerating band; the
    # interval found by the report agrees with the grid's spectral abscissa (a second path)
    r = obstab.pmsm.stability(obstab.Config.defaults(), points=401)
    assert len(r.unstable) >= 1
    lo, hi = r.unstable[0]
    inside = (r.speed_pu > lo) & (r.speed_pu < hi)
    # (the double zero eigenvalue of (38) at zero speed gives exactly 0 there)
    assert inside.any() and (r.grid_max_real_part[inside] >= 0).all() and (r.grid_max_real_part[inside] > 0).any()
    assert r.grid_max_real_part.max() <= r.max_real_part


@pytest.mark.parametrize("keys", [{}, LARGE_SPMSM], ids=["paper", "large_spmsm"])
def test_pmsm_map_equals_the_program(keys):
    args = ["pmsm", "map", "--speed-points", "9", "--current-points", "4", "--current-max", "1.2"]
    ref = cli_json(args, keys)
    m = obstab.pmsm.map(config_of(keys), speed_points=9, current_points=4, current_max=1.2)
    assert m.max_real_part.shape == (9, 4)
    assert np.array_equal(m.speed_pu, ref["speed_pu"]) and np.array_equal(m.current_pu, ref["current_pu"])
    assert np.array_equal(m.max_real_part, ref["max_real_part"])
    assert m.verdict.tolist() == ref["verdict"]


def test_pmsm_matrix_equals_the_program():
    ref = cli_json(["pmsm", "matrix", "--speed", "0.3", "--loop", "resistance"], SMALL_IPMSM)
    d = obstab.pmsm.matrix(config_of(SMALL_IPMSM), speed=0.3, loop="resistance")
    assert np.array_equal(d["A"], ref["A"]) and d["states"] == ref["states"]


@pytest.mark.parametrize("keys,loop,speed", [({}, "flux", 0.5), (SMALL_IPMSM, "speed", 0.2),
                                             (SMALL_IPMSM, "resistance", 0.05)])
def test_pmsm_loop_bode_and_margins_equal_the_program(keys, loop, speed):
    ref = cli_json(["pmsm", "bode", "--loop", loop, "--speed", str(speed), "--points", "50"], keys)
    lp = obstab.pmsm.Loop(config_of(keys), loop=loop, speed=speed)
    w = obstab.core.logspace(0.1, 1e5, 50)
    b = lp.bode(w)
    for k in ("w_rad_s", "re", "im", "mag_db", "phase_deg"):
        assert np.array_equal(b[k], ref[k]), k
    assert np.array_equal(lp.frequency_response(w), b["re"] + 1j * b["im"])
    mg = lp.margins()  # the program: max(2000, --points) frequencies over [--w-min, --w-max]
    for k in ("gain_margin_db", "phase_crossover_w", "phase_margin_deg", "gain_crossover_w"):
        expected = ref["margins"][k]
        assert (np.isnan(mg[k]) or np.isinf(mg[k])) if expected is None else mg[k] == expected, k
    poles = np.array([p["re"] + 1j * p["im"] for p in ref["closed_loop_poles"]])
    assert np.array_equal(mg["closed_loop_poles"], poles)
    assert np.array_equal(lp.poles(), poles)
    assert mg["closed_loop_stable"] == ref["closed_loop_stable"]


def test_pmsm_loop_closes_to_the_locus():
    # closing the broken flux loop gives the eigenvalues of (38) at the same speed (two paths)
    c = obstab.Config.defaults()
    lp = obstab.pmsm.Loop(c, loop="flux", speed=0.4)
    A = obstab.pmsm.matrix(c, speed=0.4)["A"]
    eig = np.sort_complex(np.linalg.eigvals(A))
    assert np.allclose(np.sort_complex(lp.poles()), eig, rtol=1e-9, atol=1e-9 * np.abs(eig).max())


def test_to_scipy_gives_the_same_response():
    scipy_signal = pytest.importorskip("scipy.signal")
    lp = obstab.pmsm.Loop(config_of(SMALL_IPMSM), loop="flux", speed=0.5)
    ss = lp.to_scipy()
    assert isinstance(ss, scipy_signal.StateSpace)
    w = np.array([1.0, 30.0, 700.0])
    # C (j w I - A)^-1 B + D with numpy's solver on the exported matrices (another path)
    h = [(ss.C @ np.linalg.solve(1j * wk * np.eye(ss.A.shape[0]) - ss.A, ss.B) + ss.D)[0, 0] for wk in w]
    assert np.allclose(h, lp.frequency_response(w), rtol=1e-9)


def test_to_control_without_python_control_names_it():
    try:
        import control  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("python-control is importable here")
    lp = obstab.pmsm.Loop(obstab.Config.defaults(), loop="speed", speed=0.5)
    with pytest.raises(ImportError, match="python-control"):
        lp.to_control()
    with pytest.raises(ImportError, match="python-control"):
        obstab.im.SpeedLoop(obstab.Config.defaults()).to_control()


@pytest.mark.parametrize("keys", [{}, IM_2K2, IM_30K], ids=["paper", "im_2k2", "im_30k"])
def test_im_poles_equal_the_program(keys):
    ref = cli_json(["im", "poles", "--points", "7"], keys)
    p = obstab.im.poles(config_of(keys), points=7)
    kinds = np.array(ref["kind"])
    re, im = np.array(ref["re"]), np.array(ref["im"])
    obs = (re[kinds == "observer"] + 1j * im[kinds == "observer"]).reshape(7, 4)
    mot = (re[kinds == "motor"] + 1j * im[kinds == "motor"]).reshape(7, 4)
    assert np.array_equal(p.observer, obs) and np.array_equal(p.motor, mot)
    assert np.array_equal(p.speed_rpm, np.array(ref["speed_rpm"])[kinds == "motor"][::4])


@pytest.mark.parametrize("keys", [{}, IM_2K2], ids=["paper", "im_2k2"])
def test_im_map_equals_the_program(keys):
    ref = cli_json(["im", "map", "--speed-points", "7", "--slip-points", "5"], keys)
    m = obstab.im.map(config_of(keys), speed_points=7, slip_points=5)
    assert np.array_equal(m.max_real_part.ravel(), ref["max_real_part"])
    assert np.array_equal(m.stable.ravel(), ref["stable"])
    assert np.array_equal(m.critical_condition.ravel(), ref["critical_condition"])
    assert np.allclose(m.omega_e.ravel(), ref["omega_e"], rtol=1e-15, atol=1e-12)
    assert m.critical_condition_agreement == ref["summary"]["critical_condition_agreement"]


def test_im_critical_equals_the_program():
    ref = cli_json(["im", "critical", "--points", "9"], IM_30K)
    d = obstab.im.critical(config_of(IM_30K), points=9)
    for k in ("speed_rpm", "omega_r", "omega_c"):
        assert np.array_equal(d[k], ref[k]), k


@pytest.mark.parametrize("keys,speed", [({}, 300.0), (IM_2K2, 1000.0)])
def test_im_speed_loop_equals_the_program(keys, speed):
    c = config_of(keys)
    sl = obstab.im.SpeedLoop(c, speed_rpm=speed, slip=2.0)
    w = obstab.core.logspace(0.1, 1e4, 40)
    args = ["im", "bode", "--speed-rpm", repr(speed), "--slip", "2.0", "--points", "40"]
    g22 = cli_json(args, keys)
    b = sl.bode(w)
    for k in ("w_rad_s", "re", "im", "mag_db", "phase_deg"):
        assert np.array_equal(b[k], g22[k]), k
    loop = cli_json(args + ["--loop"], keys)
    b = sl.bode(w, loop=True)
    for k in ("re", "im", "mag_db", "phase_deg"):
        assert np.array_equal(b[k], loop[k]), k
    mg = sl.margins(points=40)
    assert mg["closed_loop_stable"] == loop["closed_loop_stable"]
    # G'22 from its rational (num, den) evaluated with numpy: a second path to the same response
    num, den = sl.g22()
    s = 1j * w
    assert np.allclose(np.polyval(num, s) / np.polyval(den, s), sl.g22_response(w), rtol=1e-9)


def test_simulate_pmsm_equals_the_program():
    ref = cli_json(["simulate", "pmsm", "--t-end", "0.02"], SMALL_IPMSM)
    cols = obstab.sim.simulate_pmsm(config_of(SMALL_IPMSM), t_end=0.02)
    assert list(cols) == list(ref)
    for k, v in cols.items():
        assert isinstance(v, np.ndarray) and np.array_equal(v, ref[k]), k


def test_simulate_im_equals_the_program():
    ref = cli_json(["simulate", "im", "--t-end", "0.01"], IM_2K2)
    cols = obstab.sim.simulate_im(config_of(IM_2K2), t_end=0.01)
    assert list(cols) == list(ref)
    for k, v in cols.items():
        assert np.array_equal(v, ref[k]), k


def test_tune_pmsm_equals_the_program():
    args = ["tune", "pmsm", "--points", "21", "--max-evals", "15"]
    ref = cli_json(args, SMALL_IPMSM)
    r = obstab.tune.pmsm(config_of(SMALL_IPMSM), points=21, max_evals=15)
    assert r["params"] == ref["params"] and r["objective"] == ref["objective"]
    assert r["baseline_objective"] == ref["baseline_objective"] and r["evaluations"] == ref["evaluations"]
    # the tuned configuration holds the tuned values
    for name, value in r["params"].items():
        assert r["config"].get("pmsm.observer." + name) == value


def test_result_arrays_are_the_computed_buffers():
    # one copy: numpy views of the buffers the library computed (owned by a capsule), no lists
    loc = obstab.pmsm.poles(obstab.Config.defaults(), points=11)
    for a in (loc.poles, loc.speed_pu, loc.zeta, loc.branch):
        assert isinstance(a, np.ndarray) and not a.flags.owndata and a.base is not None
    assert loc.poles.flags.f_contiguous  # Eigen's column-major matrix, rows = speeds
    m = obstab.pmsm.map(obstab.Config.defaults(), speed_points=3, current_points=2)
    assert m.verdict_code.dtype == np.int64 and m.max_real_part.dtype == np.float64


def test_im_method_keywords_equal_the_programs_options():
    ref = cli_json(["im", "critical", "--points", "5", "--method", "conventional", "--k", "1.5"], IM_2K2)
    c = config_of(IM_2K2)
    d = obstab.im.critical(c, points=5, method="conventional", k=1.5)
    assert np.array_equal(d["omega_c"], ref["omega_c"])
    assert (d["omega_c"][d["omega_r"] != 0] != 0).all()  # conventional gains: w_c = 0.533 k w_r-like, not 0
    assert c.get("im.observer.method") == "proposed"  # the configuration itself is unchanged
    with pytest.raises(obstab.InputError, match="im.observer.k"):
        obstab.im.critical(c, method="conventional", k=-1.0)


def test_the_gil_is_released_in_a_map():
    # while a worker thread computes a map, the main thread keeps running Python code; with the GIL
    # held for the whole computation it could not run between the worker's start and its end
    import threading

    c = obstab.Config.defaults()
    started = threading.Event()
    done = []

    def work():
        started.set()
        done.append(obstab.pmsm.map(c, speed_points=401, current_points=21))

    t = threading.Thread(target=work)
    t.start()
    started.wait()
    ticks = 0
    while t.is_alive():
        ticks += 1
    t.join()
    assert done and done[0].max_real_part.shape == (401, 21)
    assert ticks > 100
