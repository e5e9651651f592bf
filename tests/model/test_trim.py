"""Gliding-turn trim: residual, physics identities, mirror symmetry, refusals."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spiralctl.errors import InputError, StallError, TrimError
from spiralctl.model import numeric as model
from spiralctl.model.trim import longitudinal_quasi_equilibrium, solve_trim, stall_bank, trim

LATERAL = ("beta", "p", "r", "phi", "delta_a", "delta_r", "psi_dot")
LONGITUDINAL = ("alpha", "q", "theta", "delta_e", "load_factor", "gamma")


def test_fig4_trim_is_an_equilibrium(ac, fig4):
    assert fig4.residual < 1e-10
    xdot = model.rhs(fig4.x, fig4.u, fig4.V, ac)
    np.testing.assert_allclose(xdot, 0, atol=1e-10)  # Eqs. (6)-(7) vanish too
    gamma, _gd, n, cy = model.outputs(fig4.x, fig4.u, fig4.V, ac)
    assert gamma == pytest.approx(math.radians(-11.5), abs=1e-12)
    assert cy == pytest.approx(0, abs=1e-12)  # Eq. (10): coordinated
    assert fig4.alpha < ac.alpha_stall
    assert fig4.Cs < 0  # spiral divergence (Eq. 17)
    assert fig4.Cl_alpha > 0  # same sign as r0 (Sec. III.B)


def test_level_turn_physics(ac):
    """Wings level, the lift balances the weight's normal part: n = cos(gamma)."""
    t = trim(ac, 40.0, 0.0, math.radians(-5))
    assert t.psi_dot == 0 and t.beta == pytest.approx(0, abs=1e-14)
    assert t.load_factor == pytest.approx(math.cos(math.radians(-5)), rel=1e-3)
    assert math.isinf(t.turn_radius)
    # banked: the radius is V cos(gamma)/psi_dot and psi_dot ~ g tan(phi)/V
    b = trim(ac, 40.0, math.radians(30), 0.0)
    assert b.psi_dot == pytest.approx(ac.g * math.tan(math.radians(30)) / 40.0, rel=0.02)


@pytest.mark.slow  # (250 trims drawn over the envelope)
@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(phi_deg=st.floats(-75, 75), gamma_deg=st.floats(-30, 0), frac=st.floats(0, 1))
def test_trim_residual_over_the_envelope(ac, phi_deg, gamma_deg, frac):
    phi, gamma = math.radians(phi_deg), math.radians(gamma_deg)
    n = math.cos(gamma) / math.cos(phi)
    v_stall = ac.stall_speed(n)
    V = 1.02 * v_stall + frac * max(60.0 - 1.02 * v_stall, 0.0)
    # The bank at which this V and gamma reach alpha_stall, found independently
    # (alpha fixed, bank unknown): the refusal must agree with it both ways.
    phi_s = stall_bank(ac, V, gamma)
    try:
        t = trim(ac, V, phi, gamma)
    except StallError as e:
        assert phi_s is not None and abs(phi) >= phi_s - 1e-9, str(e)
        return
    assert t.residual < 1e-10
    assert t.alpha < ac.alpha_stall
    assert phi_s is None or abs(phi) < phi_s + 1e-9


@pytest.mark.parametrize("phi_deg,gamma_deg,V", [(40, -11.5, 35), (70, -25, 55), (15, -3, 30)])
def test_mirrored_bank_mirrors_lateral_states(ac, phi_deg, gamma_deg, V):
    a = trim(ac, V, math.radians(phi_deg), math.radians(gamma_deg)).as_dict()
    b = trim(ac, V, -math.radians(phi_deg), math.radians(gamma_deg)).as_dict()
    for k in LATERAL:
        assert b[k] == pytest.approx(-a[k], rel=1e-9, abs=1e-13), k
    for k in LONGITUDINAL:
        assert b[k] == pytest.approx(a[k], rel=1e-9, abs=1e-13), k


def test_batch_trim_equals_one_by_one(ac):
    phi = np.radians(np.linspace(0, 50, 7))
    gamma = np.radians(np.linspace(-20, 0, 7))
    z, res, _ = solve_trim(ac, 35.0, phi, gamma)
    assert np.all(res < 1e-10)
    for i in range(7):
        t = trim(ac, 35.0, phi[i], gamma[i])
        np.testing.assert_allclose(z[:, i], [t.alpha, t.beta, t.theta, t.psi_dot, t.delta_e,
                                             t.delta_a, t.delta_r], rtol=1e-9, atol=1e-12)


def test_stall_is_refused_with_numbers(ac):
    with pytest.raises(StallError, match=r"alpha = \d+\.\d+ deg.*alpha_stall = 15 deg"):
        trim(ac, 35.0, math.radians(60), math.radians(-11.5))
    with pytest.raises(StallError, match=r"even wings level .* stall speed \(26\.\d m/s"):
        trim(ac, 26.0, math.radians(60), math.radians(-11.5))


@pytest.mark.parametrize("args", [(-3, 0.5, -0.1), (0, 0.5, -0.1), (math.nan, 0.5, 0),
                                  (35, math.radians(95), 0), (35, 0.1, math.radians(-95)),
                                  (35, math.inf, 0)])
def test_bad_condition_is_input_error(ac, args):
    with pytest.raises(InputError):
        trim(ac, *args)


def test_no_solution_is_trim_error(ac):
    # An elevator so weak that no deflection within travel balances Cm0.
    weak = ac.with_derivatives(Cmde=-0.01)
    with pytest.raises(TrimError):
        trim(weak, 35.0, math.radians(30), math.radians(-5))


def test_longitudinal_quasi_equilibrium(ac, fig4):
    u = fig4.u + [math.radians(-5), 0, 0]
    x1 = longitudinal_quasi_equilibrium(ac, fig4.x, u, fig4.V)
    f = model.rhs(x1, u, fig4.V, ac)
    assert abs(f[0]) < 1e-12 and abs(f[3]) < 1e-12
    np.testing.assert_array_equal(x1[[1, 2, 4, 5, 6]], fig4.x[[1, 2, 4, 5, 6]])
    assert x1[0] > fig4.alpha  # the pull raises alpha (Sec. III.A)


def _ranged(lo="5 deg", hi="15 deg"):
    """The shipped aircraft with the alpha range of its data given in the file."""
    from spiralctl.aircraft.aircraft_file import default_aircraft_path, parse_aircraft

    text = default_aircraft_path().read_text().replace(
        'surface_rate_max = "60 deg/s"\n',
        f'surface_rate_max = "60 deg/s"\nalpha_data_min = "{lo}"\nalpha_data_max = "{hi}"\n')
    assert "alpha_data_min" in text
    return parse_aircraft(text, "ranged.toml")


def test_trim_outside_the_data_range_warns_inside_does_not():
    import warnings

    from spiralctl.aircraft.aircraft_file import AircraftWarning

    ac = _ranged()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        inside = trim(ac, 35.0, math.radians(30), math.radians(-5))  # alpha 9.1 deg
    assert ac.alpha_data_min < inside.alpha < ac.alpha_data_max
    with pytest.warns(AircraftWarning) as w:
        out = trim(ac, 50.0, math.radians(30), math.radians(-5))  # alpha 2.8 deg
    (msg,) = [str(x.message) for x in w]
    assert msg == ("ranged.toml: the gliding turn at V = 50 m/s, phi = 30 deg, gamma = -5 deg "
                   f"trims at alpha = {math.degrees(out.alpha):.2f} deg, outside the alpha range "
                   "of its aerodynamic data, 5.00..15.00 deg (limits.alpha_data_min, "
                   "alpha_data_max): the derivatives are extrapolated there")
    assert "\n" not in msg and out.alpha < ac.alpha_data_min
    # the same trim without a range in the file: silent
    import dataclasses

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        trim(dataclasses.replace(ac, alpha_data_min=None, alpha_data_max=None), 50.0,
             math.radians(30), math.radians(-5))


def test_speed_free_trims_warn_once_outside_the_data_range():
    from spiralctl.aircraft.aircraft_file import AircraftWarning
    from spiralctl.model.trim import trim_power_off, trim_speed_free

    ac = _ranged()
    with pytest.warns(AircraftWarning, match=r"trims at alpha = 2\.\d\d deg, outside") as w:
        trim_speed_free(ac, 50.0, math.radians(30), math.radians(-5))
    assert len(w) == 1
    # the power-off glide solves gamma by many trims: one warning, for the answer
    with pytest.warns(AircraftWarning, match="extrapolated") as w:
        t = trim_power_off(ac, 50.0, math.radians(30))
    assert len(w) == 1 and f"gamma = {math.degrees(t.gamma):g} deg" in str(w[0].message)


def test_cli_trim_outside_the_data_range_prints_one_warning_line(tmp_path):
    import subprocess
    import sys

    from spiralctl.aircraft.aircraft_file import default_aircraft_path

    f = tmp_path / "ranged.toml"
    f.write_text(default_aircraft_path().read_text().replace(
        'surface_rate_max = "60 deg/s"\n',
        'surface_rate_max = "60 deg/s"\nalpha_data_min = "5 deg"\nalpha_data_max = "15 deg"\n'))

    def run(V):
        return subprocess.run([sys.executable, "-m", "spiralctl", "trim", "--aircraft", str(f),
                               "--V", V, "--phi", "30", "--gamma", "-5"], capture_output=True,
                              text=True, timeout=120)

    p = run("50")
    assert p.returncode == 0 and "alpha" in p.stdout
    assert p.stderr.startswith(f"spiralctl: warning: {f}: the gliding turn at V = 50 m/s") and \
        p.stderr.count("\n") == 1 and "derivatives are extrapolated" in p.stderr
    p = run("35")
    assert p.returncode == 0 and p.stderr == ""


def test_a_root_beyond_90_deg_of_alpha_is_spurious_and_beyond_the_stall_is_a_stall(ac):
    """At V = 55 m/s, gamma = -25 deg the stall bank is 71.02 deg. Newton from the
    coordinated-turn guess at 89 deg of bank lands on a root with alpha = 209.56 deg,
    which was reported as a turn that 'needs alpha = 209.56 deg': a spurious root,
    now refused as such, and the error is the stall's, with its bank. The batch
    trims of a map give the same verdict and reason."""
    from spiralctl.codes import TRIM_INFEASIBLE as INFEAS
    from spiralctl.maps.recovery import trim_cells
    from spiralctl.model.trim import unphysical

    V, g = 55.0, math.radians(-25.0)
    z, res, _ = solve_trim(ac, V, math.radians(89.0), g)
    assert res[0] < 1e-10 and math.degrees(z[0, 0]) > 90  # the spurious root is there
    why = unphysical(z, V, math.radians(89.0), g, ac.param_vector())[0]
    assert "beyond +-90 deg" in why and "spurious" in why
    ps = stall_bank(ac, V, g)
    assert math.degrees(ps) == pytest.approx(71.02, abs=0.01)
    for ph in (72.0, 80.0, 89.0):
        with pytest.raises(StallError, match="at a bank of 71.02 deg"):
            trim(ac, V, math.radians(ph), g)
    _, cls, reason = trim_cells(ac, np.full(3, V), np.radians([70.0, 72.0, 89.0]),
                                np.full(3, g))
    assert cls[0] == -1 and list(cls[1:]) == [INFEAS, INFEAS]
    assert list(reason[1:]) == ["no gliding turn below the stall"] * 2
