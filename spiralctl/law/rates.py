"""The arithmetic of the recovery law and of the sequenced pilot, defined once.

:func:`law_rates` is the recovery law of :mod:`spiralctl.law.law` and
:func:`pilot_rates` the pilot of :mod:`spiralctl.law.pilot`, each one plain
Python function of floats with its numbers named: the specification. The
law's one-flight controllers (:class:`spiralctl.law.law.LawController`,
:class:`spiralctl.law.pilot.PilotController`) call them as they are; the
compiled kernel (:mod:`spiralctl.maps._kernel_jit`) compiles the same
functions with ``numba.njit`` and flies the maps with them. They use
nothing but :mod:`math` and the builtins ``min``, ``max`` and ``abs``, so
that both can; both read the flight-path angle of Eq. (8) of [1]_ from the
state.

The kernel takes a flight's numbers as one vector, the *law vector* (one
column per flight of :func:`spiralctl.maps.kernel.fly_chunk`). Its slots are
named here, and read by these names everywhere:

* slots 0 to :data:`N_NUMBERS` - 1: the controller's numbers, in the order
  of the parameters of :func:`law_rates` after the state (``ALPHA0`` to
  ``TAU_AW``), or of :func:`pilot_rates` (``P_DELTA_E0`` to ``P_RATE_MAX``),
  as :data:`CONTROLLER` says;
* then how the kernel flies it: :data:`T_ENGAGE` (the controller engages at
  this time, the surfaces held before; with a clock state only),
  :data:`N_STATES` (the controller's own states: 4 for the law, the servo
  positions and the alpha-error integral; 3 for the pilot, the surface
  positions), :data:`PHI0` (the bank of the trim, where the time to wings
  level starts), :data:`CLOCK` (1: one more state, the time, follows the
  controller's), :data:`CONTROLLER` (:data:`LAW` or :data:`PILOT`).

References
----------
.. [1] *Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a
   Spiral Dive*, Eqs. (8), (21).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["law_rates", "pilot_rates", "vectors", "N_LAW", "N_NUMBERS", "LAW_NUMBERS",
           "PILOT_NUMBERS",
           "LAW", "PILOT", "T_ENGAGE", "N_STATES", "PHI0", "CLOCK", "CONTROLLER",
           "LAW_STATES", "PILOT_STATES"]

#: The recovery law's numbers (slots 0-29 of the law vector), the parameters of
#: :func:`law_rates` after the state, in order.
(ALPHA0, Q0, DELTA_E0, ALPHA_LEVEL, K_GAMMA, GAMMA_REF, ALPHA_PULL, PHI_PULL_FULL,
 PHI_PULL_NONE, K_A_BETA, K_A_P, K_A_R, K_A_PHI, K_R_BETA, K_R_P, K_R_R, K_R_PHI, K_ALPHA, K_Q,
 K_Z, K_FF, DELTA_E_MIN, DELTA_A_MIN, DELTA_R_MIN, DELTA_E_MAX, DELTA_A_MAX, DELTA_R_MAX,
 RATE_MAX, TAU, TAU_AW) = range(30)
LAW_NUMBERS = ("alpha0", "q0", "delta_e0", "alpha_level", "k_gamma", "gamma_ref", "alpha_pull",
               "phi_pull_full", "phi_pull_none", "k_a_beta", "k_a_p", "k_a_r", "k_a_phi",
               "k_r_beta", "k_r_p", "k_r_r", "k_r_phi", "k_alpha", "k_q", "k_z", "k_ff",
               "delta_e_min", "delta_a_min", "delta_r_min", "delta_e_max", "delta_a_max",
               "delta_r_max", "rate_max", "tau", "tau_aw")
#: The sequenced pilot's numbers (the same slots), the parameters of
#: :func:`pilot_rates` after the state, in order.
(P_DELTA_E0, P_DELTA_A0, P_DELTA_R0, P_ALPHA0, P_Q0, P_ALPHA_LEVEL, P_ALPHA_MAX, P_K_PHI,
 P_P_MAX, P_L_P, P_L_DA, P_K_P, P_N_DR, P_K_BETA, P_K_GAMMA, P_GAMMA_REF, P_K_FF, P_K_ALPHA,
 P_K_Q, P_PHI_PULL_FULL, P_PHI_PULL_NONE, P_TAU_NM, P_DELTA_E_MIN, P_DELTA_A_MIN,
 P_DELTA_R_MIN, P_DELTA_E_MAX, P_DELTA_A_MAX, P_DELTA_R_MAX, P_RATE_MAX) = range(29)
PILOT_NUMBERS = ("delta_e0", "delta_a0", "delta_r0", "alpha0", "q0", "alpha_level",
                 "alpha_max", "k_phi", "p_max", "L_p", "L_da", "k_p", "N_dr", "k_beta",
                 "k_gamma", "gamma_ref", "k_ff", "k_alpha", "k_q", "phi_pull_full",
                 "phi_pull_none", "tau_nm", "delta_e_min", "delta_a_min", "delta_r_min",
                 "delta_e_max", "delta_a_max", "delta_r_max", "rate_max")
#: Slots of the controllers' numbers.
N_NUMBERS = 30
#: How the kernel flies the controller (see the module's text).
T_ENGAGE, N_STATES, PHI0, CLOCK, CONTROLLER = range(N_NUMBERS, N_NUMBERS + 5)
#: Length of the law vector.
N_LAW = N_NUMBERS + 5
#: Codes of :data:`CONTROLLER`.
LAW, PILOT = 0, 1
#: The controllers' own states (:data:`N_STATES`).
LAW_STATES, PILOT_STATES = 4, 3


def law_rates(alpha, beta, p, q, r, phi, theta, delta_e, delta_a, delta_r, z,
              alpha0, q0, delta_e0, alpha_level, k_gamma, gamma_ref, alpha_pull,
              phi_pull_full, phi_pull_none, k_a_beta, k_a_p, k_a_r, k_a_phi,
              k_r_beta, k_r_p, k_r_r, k_r_phi, k_alpha, k_q, k_z, k_ff,
              delta_e_min, delta_a_min, delta_r_min, delta_e_max, delta_a_max, delta_r_max,
              rate_max, tau, tau_aw):
    """The recovery law at one state: its servo rates and what they follow.

    Parameters
    ----------
    alpha, beta, p, q, r, phi, theta : float
        Airframe state [rad, rad/s] (Euler angles).
    delta_e, delta_a, delta_r, z : float
        Servo positions [rad] and the integral of the alpha error [rad s].
    alpha0, q0, delta_e0 : float
        Trim alpha, pitch rate and elevator where the law engaged [rad, rad/s, rad].
    alpha_level : float
        Wings-level alpha at gamma_ref of the design aircraft [rad].
    k_gamma, gamma_ref, alpha_pull : float
        The pull-up command ``alpha_level + k_gamma (gamma_ref - gamma)``,
        capped at `alpha_pull` = alpha_stall - alpha_margin [-, rad, rad].
    phi_pull_full, phi_pull_none : float
        Pull schedule: full for |phi| <= phi_pull_full, none for |phi| >=
        phi_pull_none, a cosine blend between [rad].
    k_a_beta, k_a_p, k_a_r, k_a_phi, k_r_beta, k_r_p, k_r_r, k_r_phi : float
        The lateral LQR gain K (aileron row, rudder row):
        ``[delta_a, delta_r] = -K [beta, p, r, phi]``.
    k_alpha, k_q, k_z : float
        The elevator LQR gain on [alpha - alpha_ref, q - q0, z].
    k_ff : float
        Static elevator per alpha, -Cma/Cmde [-].
    delta_e_min, delta_a_min, delta_r_min, delta_e_max, delta_a_max, delta_r_max : float
        Travel of the three surfaces [rad].
    rate_max, tau : float
        Servo rate limit [rad/s] and time constant [s].
    tau_aw : float
        Time constant of the back-calculation anti-windup [s].

    Returns
    -------
    tuple of float
        The rates of delta_e, delta_a, delta_r [rad/s] and of z [rad]; then the
        alpha command [rad] and the surface commands before the travel limits
        (delta_e, delta_a, delta_r) [rad].
    """
    sg = (math.sin(theta) * math.cos(beta) * math.cos(alpha)  # [1] Eq. (8)
          - math.sin(phi) * math.cos(theta) * math.sin(beta)
          - math.cos(phi) * math.cos(theta) * math.cos(beta) * math.sin(alpha))
    gamma = math.asin(min(max(sg, -1.0), 1.0))
    a_up = min(alpha_level + k_gamma * (gamma_ref - gamma), alpha_pull)
    s = min(max((abs(phi) - phi_pull_full) / (phi_pull_none - phi_pull_full), 0.0), 1.0)
    pull = 0.5 * (1.0 + math.cos(math.pi * s))
    a_ref = min(alpha0 + pull * (a_up - alpha0), alpha_pull)
    da = -(k_a_beta * beta + k_a_p * p + k_a_r * r + k_a_phi * phi)
    dr = -(k_r_beta * beta + k_r_p * p + k_r_r * r + k_r_phi * phi)
    de = (delta_e0 + k_ff * (a_ref - alpha0) - k_alpha * (alpha - a_ref) - k_q * (q - q0)
          - k_z * z)
    de_c = min(max(de, delta_e_min), delta_e_max)
    da_c = min(max(da, delta_a_min), delta_a_max)
    dr_c = min(max(dr, delta_r_min), delta_r_max)
    # Back-calculation anti-windup: while the elevator command is clipped, bleed
    # the integral so the unclipped command returns to the limit in ~tau_aw
    # (continuous in the state, unlike conditional integration, which makes an
    # adaptive integrator chatter at the switch).
    dz = alpha - a_ref + (de_c - de) / (-k_z * tau_aw)
    return (min(max((de_c - delta_e) / tau, -rate_max), rate_max),
            min(max((da_c - delta_a) / tau, -rate_max), rate_max),
            min(max((dr_c - delta_r) / tau, -rate_max), rate_max),
            dz, a_ref, de, da, dr)


def pilot_rates(alpha, beta, p, q, r, phi, theta, delta_e, delta_a, delta_r,
                delta_e0, delta_a0, delta_r0, alpha0, q0, alpha_level, alpha_max, k_phi,
                p_max, L_p, L_da, k_p, N_dr, k_beta, k_gamma, gamma_ref, k_ff, k_alpha, k_q,
                phi_pull_full, phi_pull_none, tau_nm, delta_e_min, delta_a_min, delta_r_min,
                delta_e_max, delta_a_max, delta_r_max, rate_max):
    """The sequenced pilot at one state: the surface rates and the commands.

    Parameters
    ----------
    alpha, beta, p, q, r, phi, theta : float
        Airframe state [rad, rad/s] (Euler angles).
    delta_e, delta_a, delta_r : float
        Surface positions [rad].
    delta_e0, delta_a0, delta_r0 : float
        Trim controls where the pilot took over [rad].
    alpha0, q0 : float
        Trim alpha and pitch rate there [rad, rad/s].
    alpha_level, alpha_max : float
        Wings-level alpha at gamma_ref, and the cap of the alpha command (the
        load-factor limit's alpha, at most alpha_stall - alpha_margin) [rad].
    k_phi, p_max : float
        Roll-rate command ``-clip(k_phi phi, -p_max, p_max)`` [1/s, rad/s].
    L_p, L_da, k_p : float
        Roll damping [1/s], aileron power [1/s^2], roll-rate error gain as a
        multiple of |L_p| [-].
    N_dr, k_beta : float
        Rudder yaw power [1/s^2] and sideslip gain [1/s^2].
    k_gamma, gamma_ref : float
        Pull-out command ``alpha_level + k_gamma (gamma_ref - gamma)`` [-, rad].
    k_ff, k_alpha, k_q : float
        Static elevator per alpha and the (alpha, q) loop's gains [-, -, s].
    phi_pull_full, phi_pull_none : float
        Pull schedule on |phi| [rad].
    tau_nm : float
        Neuromuscular lag [s].
    delta_e_min, delta_a_min, delta_r_min, delta_e_max, delta_a_max, delta_r_max : float
        Travel [rad].
    rate_max : float
        Surface rate limit [rad/s].

    Returns
    -------
    tuple of float
        The surface rates (delta_e, delta_a, delta_r) [rad/s], then the
        commands before the travel limits [rad].
    """
    p_cmd = -min(max(k_phi * phi, -p_max), p_max)
    da = delta_a0 + (-L_p * p_cmd + k_p * abs(L_p) * (p_cmd - p)) / L_da
    dr = delta_r0 + k_beta * beta / N_dr
    sg = (math.sin(theta) * math.cos(beta) * math.cos(alpha)  # [1] Eq. (8)
          - math.sin(phi) * math.cos(theta) * math.sin(beta)
          - math.cos(phi) * math.cos(theta) * math.cos(beta) * math.sin(alpha))
    gamma = math.asin(min(max(sg, -1.0), 1.0))
    a_cmd = min(alpha_level + k_gamma * (gamma_ref - gamma), alpha_max)
    de_pull = (delta_e0 + k_ff * (a_cmd - alpha0) - k_alpha * (alpha - a_cmd)
               - k_q * (q - q0))
    s = min(max((abs(phi) - phi_pull_full) / (phi_pull_none - phi_pull_full), 0.0), 1.0)
    de = delta_e0 + 0.5 * (1.0 + math.cos(math.pi * s)) * (de_pull - delta_e0)
    de_c = min(max(de, delta_e_min), delta_e_max)
    da_c = min(max(da, delta_a_min), delta_a_max)
    dr_c = min(max(dr, delta_r_min), delta_r_max)
    return (min(max((de_c - delta_e) / tau_nm, -rate_max), rate_max),
            min(max((da_c - delta_a) / tau_nm, -rate_max), rate_max),
            min(max((dr_c - delta_r) / tau_nm, -rate_max), rate_max),
            de, da, dr)


def vectors(numbers: dict, names, n: int, *, controller: int, n_states: int, phi0,
            tau=None) -> np.ndarray:
    """Law vectors, shape (N_LAW, n), of n flights of one controller.

    Parameters
    ----------
    numbers : dict
        The controller's numbers by name (floats, or arrays of n).
    names : tuple of str
        Its parameters in slot order (:data:`LAW_NUMBERS` or :data:`PILOT_NUMBERS`).
    n : int
        Flights.
    controller, n_states : int
        :data:`LAW` or :data:`PILOT`, and its own states.
    phi0 : float or ndarray, shape (n,)
        Bank of each trim [rad].
    tau : float or ndarray, shape (n,), optional
        Engaged at t = tau with a clock state; None: at once, no clock.
    """
    C = np.empty((N_LAW, n))
    for i, name in enumerate(names):
        C[i] = numbers[name]
    C[len(names):N_NUMBERS] = 0.0
    C[T_ENGAGE] = -math.inf if tau is None else tau
    C[N_STATES] = n_states
    C[PHI0] = phi0
    C[CLOCK] = 0.0 if tau is None else 1.0
    C[CONTROLLER] = controller
    return C
