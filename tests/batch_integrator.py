"""numpy's batch integrator: n responses at once, for the tests' cross-checks only.

The same Dormand-Prince 5(4) as the map kernel (and scipy's RK45), written in
numpy over n trajectories with its own events, the summary of each run a
:class:`spiralctl.analysis.simulate.BatchResult` as the kernel's. It shares no
code with the kernel's integrator, so the two agreeing (``tests/maps``,
``tests/law``, ``tests/analysis``) checks both. The product's maps run on the
kernel only.
"""


import numpy as np

from spiralctl.analysis import criteria
from spiralctl.analysis.simulate import H_MAX, BatchResult
from spiralctl.codes import COMPLETED, DECIDED, FAILED, RUNNING, STALLED
from spiralctl.errors import InputError


# Dormand-Prince 5(4) tableau (Dormand & Prince 1980), the method of scipy's RK45.
_DP_A = (
    (),
    (1 / 5,),
    (3 / 40, 9 / 40),
    (44 / 45, -56 / 15, 32 / 9),
    (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
    (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656),
    (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
)
_DP_E = (71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40)
# Interior points of a step at which the cubic Hermite interpolants are checked.
_HERMITE = tuple((2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2)
                 for s in (0.25, 0.5, 0.75))
_FRACS = (0.0, 0.25, 0.5, 0.75)



def integrate_batch(x0, u, V, P, T: float = 20.0, *, alpha_stop=None,
                    stop_at_recovery=False, rtol: float = 1e-6, atol: float = 1e-8,
                    h0: float = 0.01, h_max: float = H_MAX, max_steps: int = 20000,
                    controller=None, phi_level: float | None = None,
                    stop_when_decided=False, gamma0=None, model=None) -> BatchResult:
    """Integrate n responses of the model at once, controls fixed, with early exit.

    The attitude is integrated as a quaternion (:func:`spiralctl.model.numeric.rhs_q`),
    so no trajectory meets a singularity. Each trajectory has its own
    adaptive Dormand-Prince 5(4) step; every iteration advances only the
    trajectories still running (the right-hand side broadcasts over them).
    A trajectory stops at T, when alpha reaches ``alpha_stop`` (checked at
    step ends and on the cubic Hermite interpolant of alpha inside each
    step), on a step-size collapse, or -- where ``stop_at_recovery`` -- at
    the first t* meeting Eq. (21) of [1]_.

    Parameters
    ----------
    x0 : ndarray, shape (7, n), or (8, n) with the speed-free model
        Initial states (the trims), Euler form [rad, rad/s] (and V [m/s]
        last, speed free); the heading starts at 0.
    u : ndarray, shape (3, n), or None
        Fixed controls (trim aileron and rudder, stepped elevator) [rad];
        ignored (may be None) when a `controller` flies.
    V : float or ndarray, shape (n,)
        Speed [m/s] (speed free: unused, the speed is the state's last row).
    P : ndarray, shape (P,) or (P, n)
        Parameter vector(s) (:meth:`Aircraft.param_vector`, or speed free
        :func:`spiralctl.model.flight.batch_params`), shared or per case.
    T : float
        Horizon [s].
    alpha_stop : float or ndarray, shape (n,), optional
        Stop when alpha reaches this [rad] (the stall); ``inf`` or None: never.
    stop_at_recovery : bool or ndarray of bool, shape (n,)
        Stop at t* (status ``recovered``) instead of integrating on to T.
    rtol, atol : float
        Local error tolerances (RMS norm over the 9 states).
    h0, h_max : float
        First and largest step [s].
    max_steps : int
        Iterations after which the trajectories still running are ``failed``.
    controller : object, optional
        A vectorised dynamic controller integrated with the airframe (e.g.
        the tests' ``tests/numpy_flights.py``, flying the law), the batch form of
        :func:`simulate`'s ``controller``. It has ``n_states`` (nc), ``x0``
        (shape (nc, n): the initial controller states), and
        ``derivative(x, xc, idx) -> xc_dot`` and ``output(x, xc, idx) -> u``
        over the running subset: ``x`` shape (7, m) airframe states in the
        Euler form, ``xc`` shape (nc, m), ``idx`` shape (m,) their indices in
        0..n-1. The integrated state becomes (9 + nc, n) (the error norm runs
        over all of it) and the controls of the airframe, of gamma_dot and of
        the load factor are ``output``. Without it the controls are `u`, fixed.
    phi_level : float, optional
        Also record the first time |phi| < phi_level [rad] (``t_level``).
    stop_when_decided : bool or ndarray of bool, shape (n,)
        Stop (status ``recovered``) once both verdicts of
        :mod:`spiralctl.analysis.criteria` are known: t* met, and gamma fallen below
        `gamma0` after it (so not sustained). A later stall is then not seen:
        use it only where the step is known not to stall (smaller than the
        stall-limit step) or for the stall-free what-if.
    gamma0 : float or ndarray, shape (n,)
        The trim flight-path angles [rad] (with `stop_when_decided`).
    model : str or FlightModel, optional
        The flight model (:mod:`spiralctl.model.flight`); default constant speed.
        Speed free, the integrated state has V as its tenth row, the height
        is the quadrature of V sin(gamma) with V varying, and ``V_max`` is
        the largest speed of each run.

    Returns
    -------
    BatchResult

    Notes
    -----
    Recovery, Eq. (21) in [1]_, is tested at step ends on the signs of
    sin(gamma) and its rate (those of gamma and gamma_dot):

    .. math:: \\operatorname{sign}\\dot\\gamma(t^*) = \\operatorname{sign}\\gamma(t^*) = +1

    with t* placed by linear interpolation of sin(gamma) (or of its rate)
    inside the step where it first holds. The height h (up) is the
    quadrature of V sin(gamma) by the cubic Hermite rule on the step-end
    values of sin(gamma) and its rate.
    """
    from spiralctl.model.flight import get_model
    from spiralctl.validate import integer, limit, positive, reals, tolerance

    T = positive(T, "horizon T", hi=limit("horizon"), unit="s")
    rtol, atol = tolerance(rtol, "rtol"), tolerance(atol, "atol")
    h0, h_max = positive(h0, "h0", unit="s"), positive(h_max, "h_max", unit="s")
    max_steps = integer(max_steps, "max_steps", lo=1, hi=100_000_000)
    x0 = reals(x0, "x0")
    V = reals(V, "V", lo=0.0, lo_open=True, unit="m/s")
    if u is not None:
        u = reals(u, "u")
    P = reals(P, "P")
    if phi_level is not None:
        phi_level = positive(phi_level, "phi_level", unit="rad")
    mdl = get_model(model)
    if x0.ndim != 2 or x0.shape[0] != mdl.n_states:
        raise InputError(f"x0 must have shape ({mdl.n_states}, n) (the {mdl.name} model's "
                         f"states of n cases), got {x0.shape}")
    free = mdl.speed_free
    x0 = np.array(x0, float, ndmin=2)
    n = x0.shape[1]
    NQ = mdl.n_qstates  # 9, or 10 with V
    nc = 0 if controller is None else int(controller.n_states)
    if not nc:
        u = np.broadcast_to(np.asarray(u, float).reshape(3, -1), (3, n))
    V = np.broadcast_to(np.asarray(V, float), (n,)).copy()
    P = np.asarray(P, float)
    per_case_P = P.ndim == 2
    a_stop = np.broadcast_to(np.inf if alpha_stop is None else np.asarray(alpha_stop, float),
                             (n,)).copy()
    stop_rec = np.broadcast_to(np.asarray(stop_at_recovery, bool), (n,)).copy()
    decide = np.broadcast_to(np.asarray(stop_when_decided, bool), (n,)).copy()
    # (a run whose sin(gamma) falls below sin(gamma0 - SIGN_TOL) after t* has failed
    # the sustained bound: spiralctl.analysis.criteria)
    sg0 = np.sin(np.broadcast_to(np.asarray(0.0 if gamma0 is None else gamma0, float), (n,))
                 - criteria.SIGN_TOL)

    def Pc(idx):
        return P[:, idx] if per_case_P else P

    def euler(yy):  # the 7-state Euler view (controllers, phi)
        return mdl.euler_state(yy[:9])[0][:7]

    def controls(yy, idx):  # u at integrated states yy (9 + nc, m) of cases idx
        return controller.output(euler(yy), yy[NQ:], idx) if nc else u[:, idx]

    def rhs(yy, idx, ui, Vi, Pi):  # derivative of the integrated state
        if not nc:
            return mdl.rhs_q(yy, ui, Vi, Pi)
        xs, xc = yy[:NQ], yy[NQ:]
        xe = euler(yy)
        return np.concatenate([mdl.rhs_q(xs, controller.output(xe, xc, idx), Vi, Pi),
                               controller.derivative(xe, xc, idx)])

    def out_gamma(yy, idx):  # sin(gamma) (Eq. 8), its rate and the load factor at yy
        g = mdl.outputs_q(yy[:NQ], controls(yy, idx), V[idx], Pc(idx))
        return g[0], g[1], g[2]

    def bank(yy):
        e0, e1, e2, e3 = yy[5:9]
        return np.arctan2(2 * (e2 * e3 + e0 * e1), e0**2 - e1**2 - e2**2 + e3**2)

    y = mdl.quaternion_state(x0[:8] if free else x0[:7])
    vmax = y[9].copy() if free else V.copy()
    if nc:
        y = np.concatenate([y, np.array(controller.x0, float).reshape(nc, n)])
    t = np.zeros(n)
    h = np.full(n, float(h0))
    status = np.zeros(n, int)
    idx_all = np.arange(n)
    k1 = rhs(y, idx_all, None if nc else u, V, Pc(idx_all))
    sgam, sgdot, nmax = out_gamma(y, idx_all)
    lvl = None if phi_level is None else float(phi_level)
    t_lvl = None if lvl is None else np.where(np.abs(x0[5]) < lvl, 0.0, np.nan)
    hgt = np.zeros(n)
    hmin = np.zeros(n)
    smin = sgam.copy()  # lowest sin(gamma) up to t* (or the end)
    amax = y[0].copy()
    t_rec = np.full(n, np.nan)
    s_at = np.full(n, np.nan)
    h_at = np.full(n, np.nan)
    s_after = np.full(n, np.nan)  # lowest sin(gamma) from t* on
    nsteps = np.zeros(n, int)
    tol = criteria.SIGN_TOL  # signs beyond round-off (spiralctl.analysis.criteria)
    at0 = (sgam > tol) & (sgdot > tol)  # Eq. (21) already holds at t = 0
    t_rec[at0], s_at[at0], h_at[at0], s_after[at0] = 0.0, sgam[at0], 0.0, sgam[at0]
    stop0 = at0 & stop_rec
    bad = ~np.all(np.isfinite(k1), axis=0)
    status[stop0] = DECIDED
    status[bad] = FAILED
    with np.errstate(all="ignore"):
        for _it in range(max_steps):
            idx = np.flatnonzero(status == RUNNING)
            if idx.size == 0:
                break
            yi, ti, Vi, Pi = y[:, idx], t[idx], V[idx], Pc(idx)
            ui = None if nc else u[:, idx]
            hi = np.minimum(np.minimum(h[idx], h_max), T - ti)
            ks = [k1[:, idx]]
            for s in range(1, 7):
                acc = yi.copy()
                for j, a in enumerate(_DP_A[s]):
                    if a:
                        acc += (hi * a) * ks[j]
                ks.append(rhs(acc, idx, ui, Vi, Pi))
            ynew = acc  # stage 7 is evaluated at the 5th-order solution (FSAL)
            err = sum(e * k for e, k in zip(_DP_E, ks) if e) * hi
            sc = atol + rtol * np.maximum(np.abs(yi), np.abs(ynew))
            en = np.sqrt(np.mean((err / sc) ** 2, axis=0))
            finite = np.isfinite(en) & np.all(np.isfinite(ks[6]), axis=0)
            ok = finite & (en <= 1.0)
            fac = np.where(finite, np.clip(0.9 * np.maximum(en, 1e-10) ** -0.2, 0.2, 5.0), 0.2)
            fac = np.where(ok, fac, np.minimum(fac, 1.0))
            h[idx] = hi * fac
            collapse = ~ok & (hi * fac < 1e-9)
            status[idx[collapse]] = FAILED
            if not ok.any():
                continue
            a_ = idx[ok]
            y0a, y1a, f0a, f1a, ha = yi[:, ok], ynew[:, ok], ks[0][:, ok], ks[6][:, ok], hi[ok]
            s1, sd1, n1 = out_gamma(y1a, a_)
            s0, sd0 = sgam[a_], sgdot[a_]
            # Height: cubic Hermite quadrature of h' = V sin(gamma).
            if free:  # V varying: Hermite on V s and its rate V' s + V s'
                g0 = f0a[9] * s0 + y0a[9] * sd0
                g1 = f1a[9] * s1 + y1a[9] * sd1
                dh = 0.5 * ha * (y0a[9] * s0 + y1a[9] * s1) + ha**2 / 12 * (g0 - g1)
                vmax[a_] = np.maximum(vmax[a_], y1a[9])
            else:
                dh = V[a_] * (0.5 * ha * (s0 + s1) + ha**2 / 12 * (sd0 - sd1))
            h1 = hgt[a_] + dh
            # alpha and sin(gamma) inside the step: cubic Hermite on end values and rates.
            am = np.maximum(y0a[0], y1a[0])
            sm = np.minimum(s0, s1)
            pts = [s0]
            for h00, h10, h01, h11 in _HERMITE:
                am = np.maximum(am, h00 * y0a[0] + h10 * ha * f0a[0] + h01 * y1a[0]
                                + h11 * ha * f1a[0])
                pts.append(h00 * s0 + h10 * ha * sd0 + h01 * s1 + h11 * ha * sd1)
                sm = np.minimum(sm, pts[-1])
            pts.append(s1)
            t1 = t[a_] + ha
            had = ~np.isnan(t_rec[a_])
            s_after[a_[had]] = np.minimum(s_after[a_[had]], sm[had])
            # Eq. (21): first step end with gamma > 0 and gamma_dot > 0.
            # sin(gamma) crossing SIGN_TOL upwards (there gamma_dot > 0) is found on the
            # interpolant too, so that a brief climb inside a long step is seen.
            frac = np.full(a_.size, np.inf)
            for j in range(1, len(pts)):
                c = ~had & np.isinf(frac) & (pts[j] > tol) & (pts[j - 1] <= tol)
                frac[c] = _FRACS[j - 1] + 0.25 * ((tol - pts[j - 1][c])
                                                  / (pts[j][c] - pts[j - 1][c]))
            end = ~had & np.isinf(frac) & (s1 > tol) & (sd1 > tol)
            frac[end] = 1.0
            c = end & (s0 > tol) & (sd0 <= tol)
            frac[c] = (tol - sd0[c]) / (sd1[c] - sd0[c])
            new_rec = np.isfinite(frac)
            if new_rec.any():
                frac = np.clip(frac, 0.0, 1.0)
                r = a_[new_rec]
                fr = frac[new_rec]
                t_rec[r] = t[r] + fr * ha[new_rec]
                s_at[r] = np.minimum(smin[r], s0[new_rec] + fr * (s1[new_rec] - s0[new_rec]))
                h_at[r] = np.minimum(hmin[r], hgt[r] + fr * dh[new_rec])
                s_after[r] = s1[new_rec]
            # commit the step
            y[:, a_] = y1a
            k1[:, a_] = f1a
            t[a_] = t1
            sgam[a_], sgdot[a_] = s1, sd1
            hgt[a_] = h1
            hmin[a_] = np.minimum(hmin[a_], h1)
            smin[a_] = np.where(had, smin[a_], np.minimum(smin[a_], sm))
            amax[a_] = np.maximum(amax[a_], am)
            nsteps[a_] += 1
            nmax[a_] = np.maximum(nmax[a_], n1)
            if lvl is not None:  # first |phi| < lvl, linear inside the step
                p0, p1 = np.abs(bank(y0a)), np.abs(bank(y1a))
                new = np.isnan(t_lvl[a_]) & (p1 < lvl)
                t_lvl[a_[new]] = t1[new] - ha[new] + ha[new] * np.clip(
                    (p0[new] - lvl) / (p0[new] - p1[new]), 0.0, 1.0)
            st = np.full(a_.size, RUNNING)
            st[t1 >= T * (1 - 1e-12)] = COMPLETED
            st[stop_rec[a_] & ~np.isnan(t_rec[a_])] = DECIDED
            st[decide[a_] & ~np.isnan(t_rec[a_]) & (s_after[a_] < sg0[a_])] = DECIDED
            st[am >= a_stop[a_]] = STALLED
            st[~np.all(np.isfinite(y1a), axis=0)] = FAILED
            status[a_] = st
        status[status == RUNNING] = FAILED
    none = np.isnan(t_rec)
    s_at[none] = smin[none]
    h_at[none] = hmin[none]
    asin = lambda v: np.arcsin(np.clip(v, -1.0, 1.0))  # noqa: E731
    return BatchResult(status=status, t_end=t, t_recovery=t_rec, gamma_min=asin(s_at),
                       height_lost=np.maximum(0.0, -h_at), alpha_max=amax, steps=nsteps,
                       load_factor_max=nmax, t_level=t_lvl, xc_end=y[NQ:] if nc else None,
                       gamma_min_after=asin(s_after), gamma_end=asin(sgam), phi_end=bank(y),
                       height_lost_total=np.maximum(0.0, -hmin), V_max=vmax)
