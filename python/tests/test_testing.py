"""obstab.testing: the predicates of obstab/testing.hpp, raising AssertionError with their message."""

import pytest

import obstab
import obstab.testing as ot
from conftest import IM_2K2, SMALL_IPMSM, config_of


def test_pmsm_loop_stable_agrees_with_the_stability_report():
    c = obstab.Config.defaults()
    r = obstab.pmsm.stability(c, points=401)
    lo, hi = r.unstable[0]  # the paper's constant-k_psi flux loop has an unstable band
    mid = 0.5 * (lo + hi)
    res = ot.check_pmsm_loop_stable(c, speed_pu=(mid - 0.01, mid + 0.01), points=5)
    assert not res and not res.ok and "FAILS" in res.message
    with pytest.raises(AssertionError) as e:
        ot.assert_pmsm_loop_stable(c, speed_pu=(mid - 0.01, mid + 0.01), points=5)
    assert str(e.value) == res.message
    # above the band the loop is stable; a margin beyond the spectral abscissa fails there
    top = (hi + 0.05, 1.0)
    ot.assert_pmsm_loop_stable(c, speed_pu=top, points=21)
    report = obstab.pmsm.stability(c, speed_min=top[0], speed_max=top[1], points=21)
    assert report.max_real_part < 0
    ot.assert_pmsm_loop_stable(c, speed_pu=top, margin=-report.max_real_part * 0.99, points=21)
    with pytest.raises(AssertionError):
        ot.assert_pmsm_loop_stable(c, speed_pu=top, margin=-report.max_real_part * 1.01, points=21)


def test_pmsm_damping_and_margins_on_a_non_paper_motor():
    c = config_of(SMALL_IPMSM)
    loc = obstab.pmsm.poles(c, speed_min=0.2, speed_max=1.0, points=9)
    zmin = loc.zeta.min()
    ot.assert_pmsm_damping_at_least(c, zmin * 0.999, speed_pu=(0.2, 1.0), points=9)
    with pytest.raises(AssertionError):
        ot.assert_pmsm_damping_at_least(c, zmin * 1.001 + 1e-12, speed_pu=(0.2, 1.0), points=9)
    pm = obstab.pmsm.Loop(c, loop="speed", speed=0.5).margins()["phase_margin_deg"]
    ot.assert_pmsm_phase_margin_at_least(c, pm - 0.01, speed_pu=(0.5, 0.5), points=1)
    with pytest.raises(AssertionError) as e:
        ot.assert_pmsm_phase_margin_at_least(c, pm + 0.01, speed_pu=(0.5, 0.5), points=1)
    assert "phase margin" in str(e.value)


def test_im_predicates():
    c = config_of(IM_2K2)
    # the proposed gains (16) match the motor: w_c = 0 (19) at every speed
    ot.assert_im_critical_frequency_zero(c, speed_rpm=(-1500, 1500), points=11)
    conv = c.copy().set("im.observer.method", "conventional")
    with pytest.raises(AssertionError):
        ot.assert_im_critical_frequency_zero(conv, speed_rpm=(100, 1500), points=5)
    res = ot.check_im_map_stable(c, speed_rpm=(-1500, 1500), slip=(-5, 5), points=7, slip_points=3)
    m = obstab.im.map(c, speed_rpm_min=-1500, speed_rpm_max=1500, speed_points=7, slip_min=-5, slip_max=5,
                      slip_points=3)
    assert res.ok == bool((m.stable == 1).all())


def test_bad_arguments_are_input_errors():
    c = obstab.Config.defaults()
    with pytest.raises(obstab.InputError):
        ot.check_pmsm_loop_stable(c, speed_pu=(1.0, 0.5))
    with pytest.raises(obstab.InputError):
        ot.check_pmsm_loop_stable(c, speed_pu=0.5)
