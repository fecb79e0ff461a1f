"""Fixtures of the obstab package tests: the obstab program (OBSTAB_CLI, set by ctest) and the
non-paper motors, as --set assignments for the program and as configurations for the package."""

import json
import os
import subprocess

import pytest

import obstab

# Motors that are not the papers' (the papers' motors are the embedded defaults).
SMALL_IPMSM = {"pmsm.R_s": 1.2, "pmsm.L_d": 0.02, "pmsm.L_q": 0.045, "pmsm.psi_pm": 0.38, "pmsm.pole_pairs": 4,
               "pmsm.U_N": 400.0, "pmsm.I_N": 5.0, "pmsm.f_N": 100.0, "pmsm.J": 0.005,
               "pmsm.T_N": 16.12}  # 3/2 x 4 x 0.38 Vs x 5 A x sqrt(2) = 16.12 N m
LARGE_SPMSM = {"pmsm.R_s": 0.05, "pmsm.L_d": 0.002, "pmsm.L_q": 0.002, "pmsm.psi_pm": 0.9, "pmsm.pole_pairs": 5,
               "pmsm.U_N": 400.0, "pmsm.I_N": 90.0, "pmsm.f_N": 50.0, "pmsm.J": 0.5, "pmsm.T_N": 300.0}
IM_2K2 = {"im.R_s": 3.0, "im.R_r": 2.2, "im.L_m": 0.40, "im.L_s": 0.412, "im.L_r": 0.412, "im.poles": 4,
          "im.f_N": 50.0, "im.U_N": 400.0, "im.I_N": 4.8, "im.rated_rpm": 1430.0, "im.P_N": 2200.0}
IM_30K = {"im.R_s": 0.10, "im.R_r": 0.07, "im.L_m": 0.030, "im.L_s": 0.0312, "im.L_r": 0.0312, "im.poles": 4,
          "im.f_N": 50.0, "im.U_N": 400.0, "im.I_N": 55.0, "im.rated_rpm": 1475.0, "im.P_N": 30000.0}
MOTORS = {"paper": {}, "small_ipmsm": SMALL_IPMSM, "large_spmsm": LARGE_SPMSM, "im_2k2": IM_2K2, "im_30k": IM_30K}


def config_of(keys):
    c = obstab.Config.defaults()
    for k, v in keys.items():
        c.set(k, v)
    return c


def run_cli(args, keys=None, check=True):
    """The obstab program with --set KEY=VALUE for each key (values as Python writes them)."""
    exe = os.environ.get("OBSTAB_CLI")
    if not exe:
        pytest.skip("OBSTAB_CLI (the obstab program) not set")
    sets = []
    for k, v in (keys or {}).items():
        sets += ["--set", f"{k}={repr(v) if isinstance(v, float) else v}"]
    r = subprocess.run([exe, "-q"] + sets + list(args), capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"obstab {' '.join(args)} failed ({r.returncode}): {r.stderr}")
    return r


def cli_json(args, keys=None):
    return json.loads(run_cli(list(args) + ["--format", "json"], keys).stdout)
