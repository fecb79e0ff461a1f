"""The error mapping: obstab's one-line InputError messages as obstab.InputError (a ValueError)
with key, value and rule, the same as the obstab program's `error:` line."""

import numpy as np
import pytest

import obstab
from conftest import run_cli


def program_error(args):
    r = run_cli(args, check=False)
    assert r.returncode == 2, r.stderr
    lines = [l for l in r.stderr.splitlines() if l.startswith("error: ")]
    assert len(lines) == 1, r.stderr
    return lines[0][len("error: "):]


def test_set_bad_value_is_the_programs_message():
    cli = program_error(["--set", "pmsm.L_d=-0.036", "pmsm", "poles"])
    with pytest.raises(obstab.InputError) as e:
        obstab.Config.defaults().set("pmsm.L_d", -0.036)
    assert isinstance(e.value, ValueError)
    assert (e.value.key, e.value.value, e.value.source) == ("pmsm.L_d", "-0.036", "set")
    # the program names its option (--set), the package its method (set); key, value, rule agree
    assert cli == "--set: " + str(e.value)[len("set: "):]
    assert e.value.rule == cli.split(": ", 2)[2]


def test_unknown_key_suggests_the_closest():
    with pytest.raises(obstab.InputError, match=r"pmsm\.L_d") as e:
        obstab.Config.defaults().set("pmsm.Ld", 0.03)
    assert "obstab.Config.keys()" in str(e.value)


def test_toml_errors_name_file_and_line(tmp_path):
    f = tmp_path / "motor.toml"
    f.write_text("[pmsm]\nR_s = 1.2\nL_q = -0.045\n")
    cli = program_error(["--config", str(f), "pmsm", "poles"])
    with pytest.raises(obstab.InputError) as e:
        obstab.Config.from_toml(str(f))
    assert str(e.value) == cli
    assert e.value.source == f"{f}:3" and e.value.key == "pmsm.L_q" and e.value.value == "-0.045"


def test_cross_key_check_on_use():
    c = obstab.Config.defaults().set("pmsm.observer.omega_delta_pu", 0.5)
    cli = program_error(["--set", "pmsm.observer.omega_delta_pu=0.5", "pmsm", "poles"])
    with pytest.raises(obstab.InputError) as e:
        obstab.pmsm.poles(c)
    assert str(e.value) == cli
    assert e.value.key == "pmsm.observer.omega_delta_pu"


def test_keyword_errors_name_the_keyword():
    c = obstab.Config.defaults()
    with pytest.raises(obstab.InputError) as e:
        obstab.pmsm.poles(c, current=-1.0)
    assert (e.value.key, e.value.value, e.value.rule, e.value.source) == ("current", "-1", "must be >= 0 (p.u.)", None)
    assert program_error(["pmsm", "poles", "--current", "-1"]) == "--" + str(e.value)
    with pytest.raises(obstab.InputError, match="loop = fluxx: must be flux or resistance"):
        obstab.pmsm.poles(c, loop="fluxx")
    with pytest.raises(obstab.InputError, match="points"):
        obstab.pmsm.poles(c, points=1)
    with pytest.raises(obstab.InputError, match="speed_pu"):
        obstab.pmsm.poles(c, speed_pu=np.array([0.2, 0.1]))
    with pytest.raises(obstab.InputError, match="w_max"):
        obstab.pmsm.Loop(c, loop="flux", speed=0.5).margins(w_min=10.0, w_max=1.0)


def test_resistance_loop_of_a_non_salient_motor():
    c = obstab.Config.defaults().set("pmsm.L_q", obstab.Config.defaults().get("pmsm.L_d"))
    with pytest.raises(obstab.InputError) as e:
        obstab.pmsm.stability(c, loop="resistance")
    assert e.value.key == "pmsm.L_q" and "non-salient" in e.value.rule


def test_config_round_trip_and_dict():
    c = obstab.Config.defaults().set("pmsm.R_s", 4.0).set("pmsm.pole_pairs", 4)
    assert c.get("pmsm.R_s") == 4.0 and c["pmsm.pole_pairs"] == 4 and c.origin("pmsm.R_s") == "set"
    again = obstab.Config.from_toml_string(c.to_toml())
    assert again.get("pmsm.R_s") == 4.0 and again.get("pmsm.pole_pairs") == 4
    d = obstab.Config.from_dict({"pmsm": {"R_s": 4.0}, "pmsm.pole_pairs": 4})
    assert d.get("pmsm.R_s") == 4.0 and d.get("pmsm.pole_pairs") == 4
    assert "pmsm.R_s" in obstab.Config.keys() and len(obstab.Config.keys()) > 50
    with pytest.raises(obstab.InputError):
        obstab.Config.from_dict({"pmsm": {"J": 0.0}})


def test_computation_error_is_a_runtime_error():
    assert issubclass(obstab.ComputationError, RuntimeError)
    assert not issubclass(obstab.ComputationError, ValueError)


def test_open_loop_is_refused_like_the_program():
    # scheduled k_psi: no PM-flux adaptation at |speed| <= omega_delta_pu, L(s) = 0 there
    cli = program_error(["--set", "pmsm.observer.psi_schedule=scheduled", "pmsm", "bode", "--loop", "flux",
                         "--speed", "0.05"])
    c = obstab.Config.defaults().set("pmsm.observer.psi_schedule", "scheduled")
    with pytest.raises(obstab.InputError) as e:
        obstab.pmsm.Loop(c, loop="flux", speed=0.05)
    assert cli.replace("--", "") == str(e.value)
