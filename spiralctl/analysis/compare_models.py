"""What the constant-speed assumption costs: one case flown on both models.

:func:`compare_models` trims one gliding turn (the same trim serves both
models: drag and thrust act along the stability x-axis and enter only the
along-path force equation), checks that the two right-hand sides agree at
t = 0 with the thrust held at its trim value (V' = 0 there, every other
derivative equal), steps the elevator, and integrates the constant-speed
model of [1]_ and the speed-free model (:mod:`spiralctl.model.flight`). It
reports the speed range, the peak load factor, both verdicts of each model,
the overspeed (V > V_NE) and overstress (n > n_limit) flags, and the first
time at which the speed-free gamma history leaves the constant-speed one by
more than a tolerance (2 deg by default).

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Secs. II-IV, Eqs. (1)-(8), (21) (full reference: the model reference, section
   The paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..model.flight import CONSTANT_SPEED, SPEED_FREE
from ..model.trim import (GlidingTurn, SpeedFreeTurn, check_elevator_step, speed_free_turn,
                          turn_of)
from .simulate import Response, simulate

__all__ = ["ModelComparison", "compare_models", "derivatives_at_trim", "GAMMA_TOL"]

#: Tolerance on |gamma_free - gamma_constant| that defines the departure time [rad].
GAMMA_TOL = math.radians(2.0)


def derivatives_at_trim(turn: SpeedFreeTurn, d_delta_e: float = 0.0):
    """Both models' derivatives at the trim state (elevator stepped by `d_delta_e`).

    Returns
    -------
    f_const : ndarray, shape (9,)
        Constant-speed derivatives, quaternion form.
    f_free : ndarray, shape (10,)
        Speed-free derivatives, quaternion form (V' last), thrust of
        ``turn.thrust_law``.
    """
    from ..validate import instance

    instance(turn, "turn", SpeedFreeTurn, "a SpeedFreeTurn (from speed_free_turn())")
    check_elevator_step(turn.turn, d_delta_e)
    t = turn.turn
    u = t.u + np.array([d_delta_e, 0.0, 0.0])
    xq = CONSTANT_SPEED.quaternion_state(t.x)
    fc = CONSTANT_SPEED.rhs_q(xq, u, t.V, t.aircraft.param_vector())
    ff = SPEED_FREE.rhs_q(np.append(xq, t.V), u, None,
                          SPEED_FREE.params(t.aircraft, turn.thrust_law))
    return fc, ff


@dataclass(frozen=True)
class ModelComparison:
    """One elevator step from one trim, on both models (SI, radians).

    Attributes
    ----------
    turn : SpeedFreeTurn
        The trim (its ``thrust`` is the thrust that trims it).
    constant, free : Response
        The constant-speed and speed-free responses.
    t_depart : float or None
        First time [s] at which |gamma_free - gamma_constant| > ``gamma_tol``
        (on the common samples), None if never.
    gamma_tol : float
        [rad].
    derivative_mismatch : float
        Largest |difference| of the two models' derivatives at t = 0 (before
        the step: at the trim) over the 9 common states, and |V'| [1/s, ...]:
        zero to rounding when the thrust is at its trim value.
    """

    turn: SpeedFreeTurn = field(repr=False)
    constant: Response = field(repr=False)
    free: Response = field(repr=False)
    t_depart: float | None
    gamma_tol: float
    derivative_mismatch: float

    def as_dict(self) -> dict:
        """JSON-ready summary (angles in degrees)."""
        deg = math.degrees

        def one(r):
            return {"status": r.status, "verdicts": r.verdicts, "t_recovery_s": r.t_recovery,
                    "V_min_m_s": float(np.min(r.V)), "V_max_m_s": float(np.max(r.V)),
                    "load_factor_max": float(np.max(r.load_factor)),
                    "gamma_min_deg": float(deg(np.min(r.gamma))),
                    "gamma_max_deg": float(deg(np.max(r.gamma))),
                    "overspeed": r.overspeed, "overstress": r.overstress,
                    "height_lost_m": r.height_lost}

        return {"trim_thrust_N": self.turn.thrust, "drag_N": self.turn.drag,
                "needs_drag_device": self.turn.needs_drag_device,
                "thrust_model": self.turn.thrust_law.kind,
                "constant_speed": one(self.constant), "speed_free": one(self.free),
                "t_depart_s": self.t_depart, "gamma_tol_deg": deg(self.gamma_tol),
                "derivative_mismatch_t0": self.derivative_mismatch}


def compare_models(turn: GlidingTurn | SpeedFreeTurn, d_delta_e: float, T: float = 20.0, *,
                   dt: float = 0.02, thrust: str | None = None,
                   gamma_tol: float = GAMMA_TOL, constant: Response | None = None
                   ) -> ModelComparison:
    """Fly one elevator step from one trim on both models.

    Parameters
    ----------
    turn : GlidingTurn or SpeedFreeTurn
        The trim.
    d_delta_e : float
        Elevator step [rad].
    T : float
        Horizon [s].
    dt : float
        Sample interval [s] of both responses.
    thrust : str, optional
        Thrust law of the speed-free run (default: the turn's, else the
        aircraft's ``[propulsion] thrust``).
    gamma_tol : float
        Departure tolerance on gamma [rad].
    constant : Response, optional
        The constant-speed response, if already computed (same step, T, dt).

    Returns
    -------
    ModelComparison
    """
    from ..validate import instance, positive

    instance(turn, "turn", (GlidingTurn, SpeedFreeTurn))
    if constant is not None:
        instance(constant, "constant", Response, "a Response (from simulate()) or None")
    positive(gamma_tol, "gamma_tol", unit="rad")
    if not (math.isfinite(gamma_tol) and gamma_tol > 0):
        raise InputError(f"gamma tolerance must be a finite number > 0, got {gamma_tol}")
    if isinstance(turn, SpeedFreeTurn) and thrust is None:
        sft = turn
    else:
        sft = speed_free_turn(turn_of(turn), thrust)
    r0 = constant if constant is not None else simulate(sft.turn, d_delta_e, T, dt=dt)
    r1 = simulate(sft, d_delta_e, T, dt=dt, model=SPEED_FREE)
    fc, ff = derivatives_at_trim(sft)
    mismatch = float(max(np.max(np.abs(ff[:9] - fc)), abs(ff[9])))
    n = min(r0.t.size, r1.t.size)
    if r0.t.size != r1.t.size:  # a run stopped early: compare on the common samples
        n = int(np.searchsorted(r1.t, min(r0.t[-1], r1.t[-1]), side="right"))
        g0 = np.interp(r1.t[:n], r0.t, r0.gamma)
    else:
        g0 = r0.gamma
    out = np.flatnonzero(np.abs(r1.gamma[:n] - g0[:n]) > gamma_tol)
    t_dep = float(r1.t[out[0]]) if out.size else None
    return ModelComparison(turn=sft, constant=r0, free=r1, t_depart=t_dep,
                           gamma_tol=float(gamma_tol), derivative_mismatch=mismatch)
