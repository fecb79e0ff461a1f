"""The stability requirements of the drive in motor.toml."""

from pathlib import Path

import pytest

import obstab
import obstab.testing as ot

MOTOR = Path(__file__).resolve().parent.parent / "motor.toml"


@pytest.fixture(scope="module")
def drive():
    return obstab.Config.from_toml(str(MOTOR))


def test_motor_file_is_read(drive):
    assert drive.get("pmsm.L_q") == 0.045 and drive.origin("pmsm.L_q").endswith("motor.toml:5")


def test_flux_loop_stable_above_omega_delta(drive):
    # with the scheduled k_psi the PM flux is not adapted below omega_delta_pu (k_psi = 0: a zero
    # eigenvalue, marginal), so the requirement starts above it
    start = drive.get("pmsm.observer.omega_delta_pu") + 0.02
    ot.assert_pmsm_loop_stable(drive, speed_pu=(start, 1.0), points=41)


def test_marginal_below_omega_delta(drive):
    res = ot.check_pmsm_loop_stable(drive, speed_pu=(0.05, 0.1), points=5)
    assert not res and "marginal" in res.message


def test_speed_loop_phase_margin(drive):
    ot.assert_pmsm_phase_margin_at_least(drive, 30.0, speed_pu=(0.1, 1.0), loop="speed", points=5)


def test_a_requirement_that_does_not_hold_says_where(drive):
    # an unreachable decay rate: the message names the failing speeds
    with pytest.raises(AssertionError, match="p.u."):
        ot.assert_pmsm_loop_stable(drive, speed_pu=(0.2, 1.0), margin=1e6, points=5)
