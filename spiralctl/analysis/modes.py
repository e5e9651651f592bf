"""Eigenvalues of the linear model, named modes, Cs, time-scale separation.

The modes of the constant-speed model (Eqs. 1-7 of [1]_, seven states) are
the short period, the roll subsidence, the Dutch roll, the spiral and the
slow kinematic flight-path mode (the constant-speed model has no phugoid).
In a banked turn the spiral and path modes couple through the kinematics
(Eqs. 6-7) and merge into one slow oscillatory pair, named
``"spiral-path"``; at the Fig. 4 condition it is lightly damped with a
period close to that of the turn.

Modes are named from their eigenvectors, never from the order of the
eigenvalues: the participation factor of state k in mode i,

.. math:: p_{ki} = \\frac{|w_{ik} v_{ki}|}{\\sum_k |w_{ik} v_{ki}|},

(v right eigenvectors, w left eigenvectors: the rows of V^-1; it does not depend on the units of the
states) is summed over four groups: longitudinal (alpha, q), directional
(beta, r), roll (p) and kinematic (phi, theta). The dominant group names the
mode: longitudinal -> short period, directional -> Dutch roll, roll -> roll
subsidence, kinematic -> spiral (real, phi-dominated), path (real,
theta-dominated) or spiral-path (oscillatory).

The time-scale separation of Sec. III of [1]_ is the ratio of the slowest
fast mode (short period, roll subsidence, Dutch roll) to the fastest slow
mode (spiral, path, spiral-path), both measured by |lambda|.
:func:`phases` locates the three phases of Sec. III in a nonlinear response.

Eq. (17) (Cs) and Eq. (13) (Cl_alpha) are :meth:`Aircraft.spiral_coefficient`
and :meth:`Aircraft.cross_coupling`; :func:`spiral_coefficient` and
:func:`cross_coupling` re-export them.

This module imports neither python-control nor matplotlib: it works on the
matrix A (a ``control.StateSpace`` is accepted too), so that ``spiralctl
eig`` starts fast.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Sec. III (phases A-C), Eqs. (13), (17); Sec. V (full reference: the model
   reference, section The paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..aircraft.aircraft_file import Aircraft
from ..errors import InputError
from ..model import numeric as model

__all__ = [
    "Mode",
    "ModeTable",
    "Phases",
    "MODE_NAMES",
    "FAST_MODES",
    "SLOW_MODES",
    "STATE_GROUPS",
    "participation_factors",
    "modes",
    "mode_table",
    "separation_ratio",
    "phases",
    "spiral_coefficient",
    "cross_coupling",
    "phugoid_periods",
]

#: The names :func:`modes` gives ("phugoid": the speed-free model only).
MODE_NAMES = ("short period", "roll subsidence", "Dutch roll", "spiral", "path", "spiral-path",
              "phugoid")
#: Modes of the fast time scale (phase A and the fast lateral modes).
FAST_MODES = ("short period", "roll subsidence", "Dutch roll")
#: Modes of the slow time scale (spiral divergence, kinematic response).
SLOW_MODES = ("spiral", "path", "spiral-path", "phugoid")
#: State groups whose summed participation names a mode.
STATE_GROUPS = {
    "longitudinal": ("alpha", "q"),
    "directional": ("beta", "r"),
    "roll": ("p",),
    "kinematic": ("phi", "theta"),
    "speed": ("V",),  # the speed-free model only
}
#: A slow mode is the phugoid if speed's participation in it is at least this
#: (and the largest of all modes); see :func:`modes`.
PHUGOID_SHARE = 0.2
#: A state is listed among a mode's dominant states from this participation.
DOMINANT_SHARE = 0.1

_LN2 = math.log(2.0)


@dataclass(frozen=True)
class Mode:
    """One mode of A: a real eigenvalue or a complex-conjugate pair.

    Attributes
    ----------
    name : str
        One of :data:`MODE_NAMES` (with " 1", " 2" appended should two
        modes of an unusual aircraft fall in the same class).
    eigenvalue : complex
        The eigenvalue (of a pair, the one with positive imaginary part) [1/s].
    oscillatory : bool
        A complex pair.
    stable : bool
        Re(eigenvalue) < 0.
    wn : float or None
        Natural frequency |lambda| [rad/s] of a pair; None for a real mode.
    zeta : float or None
        Damping ratio -Re/|lambda| of a pair [-]; None for a real mode (it is
        not defined there: ``control.damp`` prints 1 for any real pole).
    period : float or None
        2 pi / Im(lambda) [s] of a pair.
    time_constant : float
        1 / |Re(lambda)| [s] (inf if Re = 0).
    t_half : float or None
        ln 2 / -Re(lambda) [s], time to halve the amplitude, if stable.
    t_double : float or None
        ln 2 / Re(lambda) [s], time to double the amplitude, if unstable.
    participation : dict
        State name -> participation factor [-] (they sum to 1).
    dominant : tuple of str
        States with participation >= 0.1, largest first.
    group : str
        The dominant group of :data:`STATE_GROUPS`.
    eigenvector : ndarray, shape (7,)
        Right eigenvector, normalised to unit 2-norm, largest component real
        and positive (mixed units: rad and rad/s).
    """

    name: str
    eigenvalue: complex
    oscillatory: bool
    stable: bool
    wn: float | None
    zeta: float | None
    period: float | None
    time_constant: float
    t_half: float | None
    t_double: float | None
    participation: dict = field(repr=False)
    dominant: tuple
    group: str
    eigenvector: np.ndarray = field(repr=False, compare=False)

    @property
    def rate(self) -> float:
        """|lambda| [1/s]: the mode's time scale is 1 / rate."""
        return abs(self.eigenvalue)

    def as_dict(self) -> dict:
        """Plain dict (JSON-ready), each dimensional key with its unit: the eigenvalue's
        real part [1/s] and imaginary part [rad/s], wn [rad/s], times [s]."""
        lam = self.eigenvalue
        return {"name": self.name, "real_1_s": lam.real, "imag_rad_s": lam.imag,
                "oscillatory": self.oscillatory, "stable": self.stable, "wn_rad_s": self.wn,
                "zeta": self.zeta, "period_s": self.period,
                "time_constant_s": None if math.isinf(self.time_constant)
                else self.time_constant,
                "t_half_s": self.t_half, "t_double_s": self.t_double,
                "dominant": list(self.dominant), "group": self.group,
                "participation": dict(self.participation)}


@dataclass(frozen=True)
class ModeTable:
    """The named modes of a linear model and the coefficients of Sec. III of [1]_.

    Attributes
    ----------
    modes : tuple of Mode
        Fastest first (by |lambda|).
    eigenvalues : ndarray, shape (7,)
        All eigenvalues of A [1/s].
    separation : float
        Time-scale separation: min |lambda| of the fast modes over max
        |lambda| of the slow modes [-] (:func:`separation_ratio`); nan if a
        class is empty.
    Cs : float or None
        Spiral stability coefficient, Eq. (17), at the trim alpha [-].
    Cl_alpha : float or None
        Cross-coupling derivative, Eq. (13), at the trim [1/rad].
    V, phi, gamma, alpha : float or None
        The condition [m/s, rad] if built from a trim.
    """

    modes: tuple
    eigenvalues: np.ndarray = field(repr=False)
    separation: float
    Cs: float | None = None
    Cl_alpha: float | None = None
    V: float | None = None
    phi: float | None = None
    gamma: float | None = None
    alpha: float | None = None
    #: The flight model linearised (:mod:`spiralctl.model.flight`).
    model: str = "constant-speed"

    def __getitem__(self, name: str) -> Mode:
        for m in self.modes:
            if m.name == name:
                return m
        raise KeyError(f"no mode named {name!r}; modes are "
                       f"{', '.join(m.name for m in self.modes)}")

    def __contains__(self, name) -> bool:
        return any(m.name == name for m in self.modes)

    @property
    def names(self) -> tuple:
        """Mode names, in the order of :attr:`modes`."""
        return tuple(m.name for m in self.modes)

    def as_dict(self, degrees: bool = True) -> dict:
        """Plain dict (JSON-ready); the condition in degrees if `degrees`."""
        k = 180 / math.pi if degrees else 1.0
        s = "_deg" if degrees else ""
        cond = {}
        if self.V is not None:
            cond = {"V" + ("_m_s" if degrees else ""): self.V, "phi" + s: self.phi * k,
                    "gamma" + s: self.gamma * k,
                    "alpha" + s: self.alpha * k}
        if self.model != "constant-speed":
            cond["model"] = self.model
        return {**cond, "Cs": self.Cs, "Cl_alpha": self.Cl_alpha,
                "separation_ratio": self.separation,
                "modes": [m.as_dict() for m in self.modes]}


def spiral_coefficient(aircraft: Aircraft, alpha: float = 0.0) -> float:
    """Cs = Clb Cnr - Cnb Clr, Eq. (17) in [1]_, at angle of attack `alpha` [rad]."""
    from ..validate import check_angle, instance

    instance(aircraft, "aircraft", Aircraft)
    return float(aircraft.spiral_coefficient(check_angle(alpha, "alpha")))  # [1] Eq. (17)


def cross_coupling(aircraft: Aircraft, alpha: float, r: float, V: float) -> float:
    """Cl_alpha = (dClr/dalpha)_0 r_0 b / 2V, Eq. (13) in [1]_ [1/rad].

    alpha [rad], r [rad/s] and V [m/s] of the reference condition.
    """
    from ..validate import check_angle, instance, positive, real

    instance(aircraft, "aircraft", Aircraft)
    alpha, r = check_angle(alpha, "alpha"), real(r, "yaw rate r", unit="rad/s")
    return float(aircraft.cross_coupling(alpha, r, positive(V, "V", unit="m/s")))  # Eq. (13)


def _state_names(n):
    """State names of an n x n state matrix: 7 constant speed, 8 speed free."""
    from ..model.generated_free import STATE_NAMES as FREE_STATE_NAMES

    return model.STATE_NAMES if n == model.N_STATES else FREE_STATE_NAMES


def _matrix(A_or_sys) -> np.ndarray:
    A = getattr(A_or_sys, "A", A_or_sys)
    if not (isinstance(A, np.ndarray) and A.dtype.kind in "fiu"):  # a list, or a wrong type
        if isinstance(A, (str, bytes, dict)) or A is None:
            raise InputError(f"need a state matrix, got {type(A).__name__}")
        try:
            A = np.asarray(A)
        except (TypeError, ValueError):  # ragged
            raise InputError("need a state matrix: a square array of real numbers") from None
        if A.dtype.kind not in "fiu":
            raise InputError(f"need a state matrix of real numbers, got an array of {A.dtype}")
    A = np.asarray(A, dtype=float)
    if A.shape not in ((model.N_STATES, model.N_STATES), (8, 8)):
        raise InputError(f"need the 7x7 state matrix of Eqs. (1)-(7) (or 8x8 of the speed-free "
                         f"model), got shape {A.shape}")
    if not np.all(np.isfinite(A)):
        raise InputError("state matrix has non-finite entries")
    return A


def participation_factors(A_or_sys):
    """Eigenvalues and participation factors of A.

    Parameters
    ----------
    A_or_sys : ndarray, shape (7, 7), or control.StateSpace

    Returns
    -------
    w : ndarray, shape (7,)
        Eigenvalues [1/s].
    P : ndarray, shape (7, 7)
        ``P[k, i]``: participation of state k in mode i; columns sum to 1.
    V : ndarray, shape (7, 7)
        Right eigenvectors (columns).
    """
    A = _matrix(A_or_sys)
    w, vr = np.linalg.eig(A)
    # Left eigenvectors are the rows of inv(V) (so that w_i v_i = 1).
    W = np.linalg.inv(vr)
    P = np.abs(vr * W.T)
    P /= P.sum(axis=0, keepdims=True)
    return w, P, vr


def _pairs(w):
    """Index groups: each real eigenvalue alone, each conjugate pair together."""
    tol = 1e-9 * max(1.0, float(np.max(np.abs(w))))
    used, out = set(), []
    for i in np.argsort(-np.abs(w), kind="stable"):
        if i in used:
            continue
        if abs(w[i].imag) <= tol:
            out.append((i,))
            used.add(i)
            continue
        rest = [j for j in range(w.size) if j not in used and j != i]
        j = min(rest, key=lambda j: abs(w[j] - np.conj(w[i])))
        out.append((i, j) if w[i].imag > 0 else (j, i))
        used.update((i, j))
    return out


def modes(A_or_sys) -> tuple:
    """Named modes of the state matrix A (Eqs. 1-7 of [1]_, linearised).

    Parameters
    ----------
    A_or_sys : ndarray, shape (7, 7), or control.StateSpace
        State matrix (states alpha, beta, p, q, r, phi, theta).

    Returns
    -------
    tuple of Mode
        Fastest first (by |lambda|).

    Notes
    -----
    Named from the participation factors (module docstring), so the name
    of a mode follows its eigenvector continuously as the condition
    changes; two real kinematic modes are told apart by their share of phi
    against theta (spiral: phi, path: theta).
    """
    w, P, vr = participation_factors(A_or_sys)
    names = _state_names(w.size)
    gidx = {g: [names.index(s) for s in ss] for g, ss in STATE_GROUPS.items()
            if all(s in names for s in ss)}
    raw = []
    for grp in _pairs(w):
        i = grp[0]
        part = P[:, list(grp)].sum(axis=1) / len(grp)
        shares = {g: float(part[ix].sum()) for g, ix in gidx.items()}
        group = max(shares, key=shares.get)
        raw.append(dict(i=i, osc=len(grp) == 2, part=part, group=group))
    # The phugoid (speed free): the slow mode in which speed participates most.
    phugoid_id = None
    if "V" in names:
        kV = names.index("V")
        slow = [m for m in raw if m["group"] in ("kinematic", "speed")]
        # An oscillatory one first (the textbook phugoid), else a real one.
        for osc in (True, False):
            cand = [m for m in slow if m["osc"] == osc and m["part"][kV] >= PHUGOID_SHARE]
            if cand:
                phugoid_id = id(max(cand, key=lambda m: m["part"][kV]))
                break
    for m in raw:
        if m["group"] == "speed" and id(m) != phugoid_id:
            m["group"] = "kinematic"  # a speed-dominated real mode: named as kinematic
    # Base names from the dominant group.
    kin_real = [m for m in raw if m["group"] == "kinematic" and not m["osc"]
                and id(m) != phugoid_id]
    phi_k, th_k = names.index("phi"), names.index("theta")
    phi_share = {id(m): m["part"][phi_k] / (m["part"][phi_k] + m["part"][th_k]) for m in kin_real}
    spiral_id = max(phi_share, key=phi_share.get) if len(kin_real) >= 2 else None
    for m in raw:
        g, osc = m["group"], m["osc"]
        if id(m) == phugoid_id:
            m["name"] = "phugoid"
        elif g == "longitudinal":
            m["name"] = "short period"
        elif g == "directional":
            m["name"] = "Dutch roll"
        elif g == "roll":
            m["name"] = "roll subsidence"
        elif osc:
            m["name"] = "spiral-path"
        elif spiral_id is not None:
            m["name"] = "spiral" if id(m) == spiral_id else "path"
        else:
            m["name"] = "spiral" if phi_share[id(m)] >= 0.5 else "path"
    counts = {}
    for m in raw:
        counts[m["name"]] = counts.get(m["name"], 0) + 1
    seen = {}
    out = []
    for m in raw:
        name = m["name"]
        if counts[name] > 1:
            seen[name] = seen.get(name, 0) + 1
            name = f"{name} {seen[name]}"
        out.append(_mode(name, w[m["i"]], m["osc"], m["part"], m["group"], vr[:, m["i"]],
                         names))
    return tuple(out)


def _mode(name, lam, osc, part, group, v, names=model.STATE_NAMES):
    lam = complex(lam)
    sig = lam.real
    v = v / np.linalg.norm(v)
    k = int(np.argmax(np.abs(v)))
    v = v * (abs(v[k]) / v[k])
    if not osc:
        lam = complex(sig, 0.0)
        v = v.real
    wn = abs(lam) if osc else None
    order = np.argsort(-part, kind="stable")
    return Mode(
        name=name, eigenvalue=lam, oscillatory=osc, stable=sig < 0,
        wn=wn, zeta=(-sig / abs(lam)) if osc else None,
        period=(2 * math.pi / lam.imag) if osc else None,
        time_constant=(1 / abs(sig)) if sig != 0 else math.inf,
        t_half=(_LN2 / -sig) if sig < 0 else None,
        t_double=(_LN2 / sig) if sig > 0 else None,
        participation={names[j]: float(part[j]) for j in range(part.size)},
        dominant=tuple(names[j] for j in order if part[j] >= DOMINANT_SHARE),
        group=group, eigenvector=v)


def separation_ratio(mode_list) -> float:
    """Time-scale separation of Sec. III of [1]_ [-].

    min |lambda| over the fast modes (short period, roll subsidence, Dutch
    roll) divided by max |lambda| over the slow modes (spiral, path,
    spiral-path); nan if either class is empty.
    """
    if not isinstance(mode_list, (list, tuple)) or not all(isinstance(m, Mode)
                                                           for m in mode_list):
        raise InputError(f"mode_list must be a list of Mode (from modes()), got "
                         f"{type(mode_list).__name__}")
    base = [(m.name.rsplit(" ", 1)[0] if m.name[-1].isdigit() else m.name, m.rate)
            for m in mode_list]
    fast = [r for n, r in base if n in FAST_MODES]
    slow = [r for n, r in base if n in SLOW_MODES]
    if not fast or not slow:
        return math.nan
    return min(fast) / max(slow)


def mode_table(turn, model=None) -> ModeTable:
    """Named modes about a gliding turn, Cs (Eq. 17), Cl_alpha (Eq. 13), separation.

    Parameters
    ----------
    turn : GlidingTurn or SpeedFreeTurn
        The trim (:func:`spiralctl.model.trim.trim`). A = df/dx is the exact
        generated Jacobian at the trim.
    model : str or FlightModel, optional
        ``"constant-speed"`` (default: the 7 states of [1]_) or
        ``"speed-free"`` (8 states, V last, the thrust held at its trim
        value; the phugoid appears). Cs and Cl_alpha depend on the trim
        only, which both models share.

    Returns
    -------
    ModeTable

    Examples
    --------
    >>> import math
    >>> from spiralctl.aircraft.aircraft_file import default_aircraft
    >>> from spiralctl.model.trim import trim
    >>> mt = mode_table(trim(default_aircraft(), 35.0, math.radians(40), math.radians(-11.5)))
    >>> sorted(mt.names)
    ['Dutch roll', 'roll subsidence', 'short period', 'spiral-path']
    """
    from ..model import flight as _models
    from ..model.trim import GlidingTurn, SpeedFreeTurn, turn_of
    from ..validate import instance

    instance(turn, "turn", (GlidingTurn, SpeedFreeTurn))
    mdl = _models.get_model(model)
    ac = turn.aircraft
    if mdl.speed_free:
        from ..model.trim import speed_free_turn

        sft = turn if isinstance(turn, SpeedFreeTurn) else speed_free_turn(turn)
        turn = sft.turn
        A, _B = mdl.jacobians(sft.x, turn.u, None, mdl.params(ac, sft.thrust_law))
    else:
        turn = turn_of(turn)
        A, _B = model_jac(turn)
    ms = modes(A)
    return ModeTable(modes=ms, eigenvalues=np.linalg.eigvals(A), separation=separation_ratio(ms),
                     Cs=spiral_coefficient(ac, turn.alpha),
                     Cl_alpha=cross_coupling(ac, turn.alpha, turn.r, turn.V),
                     V=turn.V, phi=turn.phi, gamma=turn.gamma, alpha=turn.alpha,
                     model=mdl.name)


def phugoid_periods(turn) -> tuple:
    """Two approximations of the phugoid period [s] about a wings-level glide.

    * Lanchester's (the textbook's): ``2 pi V / (g sqrt 2)``, from a constant
      angle of attack, lift ~ V^2 and energy exchanged along the path.
    * With the lift lost to pitch rate: a statically stable aircraft that
      pitches with its path at q = gamma' holds ``Cma d_alpha + Cmq q_hat =
      0`` (q_hat = q cbar / 2V), so its lift changes by ``(CLq - CLa Cmq /
      Cma) q_hat``; the phugoid equations then give
      ``omega^2 = (2 g^2 / V^2) / (1 + K)`` with
      ``K = g cbar (CLa Cmq / Cma - CLq) / (2 V^2 CL)``, a period
      ``sqrt(1 + K)`` times Lanchester's.

    Parameters
    ----------
    turn : GlidingTurn or SpeedFreeTurn
        The trim (derivatives at its alpha; CL from its load factor).

    Returns
    -------
    (float, float)
        Lanchester's period and the pitch-rate-corrected one [s].
    """
    from ..model.trim import GlidingTurn, SpeedFreeTurn, turn_of
    from ..validate import instance

    turn = turn_of(instance(turn, "turn", (GlidingTurn, SpeedFreeTurn)))
    ac, V = turn.aircraft, turn.V
    d = lambda n: float(ac.deriv(n, turn.alpha))  # noqa: E731
    CL = turn.load_factor * ac.m * ac.g / (0.5 * ac.rho * V**2 * ac.S)
    T_l = 2 * math.pi * V / (ac.g * math.sqrt(2.0))
    K = ac.g * ac.cbar * (d("CLa") * d("Cmq") / d("Cma") - d("CLq")) / (2 * V**2 * CL)
    return T_l, T_l * math.sqrt(1 + K)


def model_jac(turn):
    """A, B of the constant-speed model at a trim."""
    return model.jacobians(turn.x, turn.u, turn.V, turn.aircraft.param_vector())


@dataclass(frozen=True)
class Phases:
    """The three phases of Sec. III of [1]_ located in a nonlinear response.

    Attributes
    ----------
    t_A : float or None
        End of phase A, the fast longitudinal motion [s]: the first time,
        after |alpha'| peaks, from which |alpha'| stays below
        ``settle`` (5 %) of its peak up to ``t_B`` (or the end).
    t_B : float or None
        Time of the first maximum of gamma [s]: from here on the lateral
        divergence and the kinematic response (phases B-C, Eqs. 19-20) turn
        the flight path down, i.e. they dominate the longitudinal rise of
        phase A. None if gamma has no interior maximum (no dive).
    alpha_A : float or None
        alpha at t_A [rad] (compare with the quasi-equilibrium alpha1).
    gamma_B : float or None
        gamma at t_B [rad].
    ratio : float or None
        t_B / t_A [-]: the separation of the phases in the response.
    """

    t_A: float | None
    t_B: float | None
    alpha_A: float | None
    gamma_B: float | None
    ratio: float | None
    settle: float = 0.05


def phases(resp, settle: float = 0.05) -> Phases:
    """Locate phases A and B of Sec. III of [1]_ in a nonlinear response.

    Parameters
    ----------
    resp : Response
        From :func:`spiralctl.analysis.simulate.simulate`.
    settle : float
        Fraction of the peak |alpha'| below which the fast longitudinal
        motion counts as settled [-].

    Returns
    -------
    Phases
    """
    from ..validate import instance, real

    from .simulate import Response

    instance(resp, "resp", Response, "a Response (from simulate())")
    real(settle, "settle fraction", lo=0.0, hi=1.0, lo_open=True, hi_open=True)
    if not 0 < settle < 1:
        raise InputError(f"settle fraction must be in (0, 1), got {settle}")
    t = np.asarray(resp.t)
    if t.size < 3:
        return Phases(None, None, None, None, None, settle)
    P = resp.turn.aircraft.param_vector()
    # alpha' (Eq. 1) is the same expression in both models, at the speed of the sample.
    Vt = resp.V if getattr(resp, "V", None) is not None else np.full(t.size, resp.turn.V)
    ad = np.array([model.rhs(resp.x[:7, i], resp.u[:, i], Vt[i], P)[0]
                   for i in range(t.size)])
    g = np.asarray(resp.gamma)
    # t_B: first interior maximum of gamma.
    imax = np.flatnonzero((g[1:-1] >= g[:-2]) & (g[1:-1] > g[2:])) + 1
    iB = int(imax[0]) if imax.size else None
    end = iB if iB is not None else t.size - 1
    ipk = int(np.argmax(np.abs(ad[: end + 1])))
    big = np.flatnonzero(np.abs(ad[: end + 1]) >= settle * abs(ad[ipk]))
    iA = int(big[-1]) + 1 if big.size else None
    if iA is not None and iA > end:
        iA = None
    tA = float(t[iA]) if iA is not None else None
    tB = float(t[iB]) if iB is not None else None
    return Phases(t_A=tA, t_B=tB, alpha_A=float(resp.alpha[iA]) if iA is not None else None,
                  gamma_B=float(g[iB]) if iB is not None else None,
                  ratio=(tB / tA) if (tA and tB) else None, settle=settle)
