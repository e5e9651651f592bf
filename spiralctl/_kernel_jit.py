"""The kernel's compiled code: numba functions of the map search, the law's flights, the trims.

:mod:`spiralctl.kernel` is the interface (inputs, threads, the choice of how
the code is loaded); this module is the code itself, compiled by numba on
first use and cached on disk (see ``docs/kernel.rst``). It allocates no
memory: every work array comes from the caller, so that its machine code
needs nothing of numba's run time and can be loaded without numba
(:mod:`spiralctl._kernel_native`).
"""

from __future__ import annotations

import contextlib
import math
from functools import partial

from numba import njit

from . import _generated_scalar as _gs
from . import _generated_scalar_free as _gsf
from .kernel import (_DONE, _FAIL, _FAULT_C, _NOT_C, _OVERSPEED_C, _OVERSTRESS_C, _REC,
                     _REC_C, _RUN, _STALL, _STALL_LIM_C, _compile_lock)

# numpy's error model: a division by zero gives inf or NaN (which the integrator
# turns into a numerical fault) instead of raising; without the check behind
# every division, the model's sin and cos of one angle also merge into one
# sincos call: the right-hand side costs about 40 % less. Fused multiply-adds
# ("contract", the one fast-math flag: no reassociation, NaN and infinities kept):
# the map about 2.5 % faster, its classes and steps the same bits, t* and the
# heights within 3.5e-11 (docs/kernel.rst).
# (numba's cache does not tell these options apart: after changing them,
# delete the cache files, *.nbi and *.nbc, of the unchanged modules.)
#: numba's options of every kernel function (and cache=True).
JIT_OPTIONS = {"error_model": "numpy", "fastmath": {"contract"}}
# (numba's cache off when spiralctl._kernel_native runs this module anew to build
# the kernel's file: see there)
_CACHE = globals().get("_NUMBA_CACHE", True)
_jit = partial(njit, cache=_CACHE, **JIT_OPTIONS)

_rhs = _jit()(_gs.rhs_q)
_outputs = _jit()(_gs.outputs_q)
# The speed-free model (10 states, V last; its parameters carry drag and thrust).
_rhs_f = _jit()(_gsf.rhs_q)
_outputs_f = _jit()(_gsf.outputs_q)
_rhs_out = _jit()(_gs.rhs_outputs_q)
_rhs_out_f = _jit()(_gsf.rhs_outputs_q)
# The trim equations (both models trim the gliding turn at constant speed).
_trim_res = _jit()(_gs.trim_residual)
_trim_jac = _jit()(_gs.trim_jacobian)

#: spiralctl.criteria.SIGN_TOL, written here so that the kernel's caches follow it
#: (tests/test_kernel.py checks the two are equal).
_SIGN_TOL = 1e-9

# Dormand-Prince 5(4) (the tableau of spiralctl.simulate).
_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176,
                                -5103 / 18656)
_A71, _A73, _A74, _A75, _A76 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
_E1, _E3, _E4, _E5, _E6, _E7 = (71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200,
                                22 / 525, -1 / 40)

@_jit()
def _stage(k, s, y, u, V, P, free):
    """k[s] = the right-hand side at y (constant-speed or speed-free model).

    For the first evaluation of a run only: a compiled function that passes
    its array arguments on to another (which numba assumes may raise) counts
    their references, atomic operations that in the step loop cost a tenth
    of the run; the loop calls the model itself."""
    if free:
        t = _rhs_f(y, u, P)
        for i in range(10):
            k[s, i] = t[i]
    else:
        t9 = _rhs(y, u, V, P)
        for i in range(9):
            k[s, i] = t9[i]

@_jit()
def _outs(y, u, V, P, free):
    """sin(gamma), its rate, the load factor."""
    if free:
        o = _outputs_f(y, u, P)
        return o[0], o[1], o[2]
    o = _outputs(y, u, V, P)
    return o[0], o[1], o[2]

@_jit()
def _bank(z):
    """Bank angle phi [rad] of the quaternion z[5:9] (as simulate's bank)."""
    e0, e1, e2, e3 = z[5], z[6], z[7], z[8]
    return math.atan2(2 * (e2 * e3 + e0 * e1), e0**2 - e1**2 - e2**2 + e3**2)

@_jit()
def _law_rates(k, s, z, nq, C):
    """k[s, nq:nq + 4] = the recovery law's servo rates and alpha-error integral
    rate at the state z (airframe, then the servo positions and the integral),
    as spiralctl.law.LawBatchController.derivative; C: the law's numbers for
    this cell (LawBatchController.kernel_constants). With C[31] = 5 states
    the law engages at t = C[30], as spiralctl.law.DelayedBatchController:
    before, the surfaces are held, and the fifth state is the clock."""
    alpha, beta, p, q, r = z[0], z[1], z[2], z[3], z[4]
    e0, e1, e2, e3 = z[5], z[6], z[7], z[8]
    n2 = e0**2 + e1**2 + e2**2 + e3**2
    phi = _bank(z)
    theta = math.asin(min(max(-2 * (e1 * e3 - e0 * e2) / n2, -1.0), 1.0))
    sg = (math.sin(theta) * math.cos(beta) * math.cos(alpha)  # Eq. (8)
          - math.sin(phi) * math.cos(theta) * math.sin(beta)
          - math.cos(phi) * math.cos(theta) * math.cos(beta) * math.sin(alpha))
    gamma = math.asin(min(max(sg, -1.0), 1.0))
    a_up = min(C[3] + C[4] * (C[5] - gamma), C[6])
    a0 = C[0]
    sp = min(max((abs(phi) - C[7]) / (C[8] - C[7]), 0.0), 1.0)
    pull = 0.5 * (1.0 + math.cos(math.pi * sp))
    a_ref = min(a0 + pull * (a_up - a0), C[6])
    da = -(C[9] * beta + C[10] * p + C[11] * r + C[12] * phi)
    dr = -(C[13] * beta + C[14] * p + C[15] * r + C[16] * phi)
    de = (C[2] + C[20] * (a_ref - a0) - C[17] * (alpha - a_ref) - C[18] * (q - C[1])
          - C[19] * z[nq + 3])
    for i in range(3):
        raw = de if i == 0 else (da if i == 1 else dr)
        cmd = min(max(raw, C[21 + i]), C[24 + i])
        k[s, nq + i] = min(max((cmd - z[nq + i]) / C[28], -C[27]), C[27])
        if i == 0:
            k[s, nq + 3] = alpha - a_ref + (cmd - raw) / (-C[19] * C[29])
    if C[31] == 5:  # engaged at t = tau (C[30]): the clock z[nq + 4] runs at 1
        if z[nq + 4] < C[30]:
            for i in range(4):
                k[s, nq + i] = 0.0
        k[s, nq + 4] = 1.0

@_jit()
def integrate(y0, u, V, P, T, alpha_stop, stop_at_rec, rtol, atol, h0, h_max,
              max_steps, res, decide, sg0, C, phi_level, W):
    """One response; the summary into `res` (as BatchResult, one row).

    ``decide``: stop (status recovered) once both verdicts are known: t*
    met and sin(gamma) fallen below ``sg0`` = sin(gamma0) after it (the
    ``stop_when_decided`` of :func:`spiralctl.simulate.integrate_batch`).

    ``C``: the recovery law's numbers (see _law_rates; empty: none, the
    controls are `u`). With a law, the state carries its 4 (or 5) states
    after the airframe's, the controls are its servo positions, and the
    error norm runs over all of it, as integrate_batch with a controller.
    ``phi_level`` >= 0: record the first time |phi| < phi_level. ``W``: the work
    array, shape (9, >= the state's length): rows 0-6 the stages, 7 the state,
    8 the stage argument.

    res: 0 status, 1 t_end, 2 t_recovery, 3 sin gamma min to t*, 4 height
    at min to t* (<= 0), 5 height min over the run, 6 alpha max, 7 load
    factor max, 8 sin gamma min after t*, 9 sin gamma at the end,
    10 bank at the end, 11 steps, 12 rhs calls, 13 largest speed and 14 largest
    load factor up to t* (or the end), 15 largest speed of the run, 16 the
    first time |phi| < phi_level (NaN: never, or not asked). An airframe
    state of 10 values is the speed-free model's (V last; `V` unused, `P`
    its parameters).
    """
    nan = math.nan
    ns = y0.shape[0]
    nc = int(C[31]) if C.shape[0] else 0  # the law's 4 (or 5) states follow
    nq = ns - nc
    free = nq == 10  # the speed-free model: V is the last airframe state
    k = W  # rows 0-6
    y = W[7]
    acc = W[8]
    for i in range(ns):
        y[i] = y0[i]
    if nc:  # the law flies: the controls are its servo positions
        for i in range(3):
            u[i] = y[nq + i]
        _law_rates(k, 0, y, nq, C)
    _stage(k, 0, y, u, V, P, free)
    calls = 1
    s0, sd0, n0 = _outs(y, u, V, P, free)
    vmax = y[9] if free else V  # largest speed and load factor up to t*
    vmax_all = vmax  # and the largest speed of the whole run
    n_to = n0
    n_y = n0  # the load factor at y (the outputs are computed at each new state)
    t = 0.0
    h = h0
    status = _RUN
    hgt = 0.0
    hmin = 0.0
    smin = s0
    amax = y[0]
    nmax = n0
    t_rec = nan
    # first |phi| < phi_level (linear inside the step; phi_level < 0: not asked),
    # at t = 0 on the bank of the trim as given, C[32], as integrate_batch does
    t_lvl = nan
    if phi_level >= 0 and (abs(C[32]) if nc else abs(_bank(y))) < phi_level:
        t_lvl = 0.0
    s_at = nan
    h_at = nan
    s_after = nan
    steps = 0
    if s0 > _SIGN_TOL and sd0 > _SIGN_TOL:
        t_rec, s_at, h_at, s_after = 0.0, s0, 0.0, s0
        if stop_at_rec:
            status = _REC
    for i in range(ns):
        if not math.isfinite(k[0, i]):
            status = _FAIL
    it = 0
    s1, sd1, n1 = s0, sd0, n0  # the outputs at the new state (of the last stage)
    while status == _RUN and it < max_steps:
        it += 1
        hi = min(min(h, h_max), T - t)
        for stage in range(1, 7):
            # the stage's argument (one loop over the stages, so that the model
            # is called at one place)
            if stage == 1:
                for i in range(ns):
                    acc[i] = y[i] + hi * _A21 * k[0, i]
            elif stage == 2:
                for i in range(ns):
                    acc[i] = y[i] + hi * (_A31 * k[0, i] + _A32 * k[1, i])
            elif stage == 3:
                for i in range(ns):
                    acc[i] = y[i] + hi * (_A41 * k[0, i] + _A42 * k[1, i]
                                          + _A43 * k[2, i])
            elif stage == 4:
                for i in range(ns):
                    acc[i] = y[i] + hi * (_A51 * k[0, i] + _A52 * k[1, i]
                                          + _A53 * k[2, i] + _A54 * k[3, i])
            elif stage == 5:
                for i in range(ns):
                    acc[i] = y[i] + hi * (_A61 * k[0, i] + _A62 * k[1, i]
                                          + _A63 * k[2, i] + _A64 * k[3, i]
                                          + _A65 * k[4, i])
            else:
                for i in range(ns):
                    acc[i] = y[i] + hi * (_A71 * k[0, i] + _A73 * k[2, i]
                                          + _A74 * k[3, i] + _A75 * k[4, i]
                                          + _A76 * k[5, i])
            if nc:
                for i in range(3):
                    u[i] = acc[nq + i]
                _law_rates(k, stage, acc, nq, C)
            # (the model called here, not through _stage: see its docstring)
            if stage == 6:  # the last stage at the new state: with its outputs
                if free:
                    g13 = _rhs_out_f(acc, u, P)
                    for i in range(10):
                        k[stage, i] = g13[i]
                    s1, sd1, n1 = g13[10], g13[11], g13[12]
                else:
                    g12 = _rhs_out(acc, u, V, P)
                    for i in range(9):
                        k[stage, i] = g12[i]
                    s1, sd1, n1 = g12[9], g12[10], g12[11]
            elif free:
                f10 = _rhs_f(acc, u, P)
                for i in range(10):
                    k[stage, i] = f10[i]
            else:
                f9 = _rhs(acc, u, V, P)
                for i in range(9):
                    k[stage, i] = f9[i]
        calls += 6
        ssum = 0.0
        finite = True
        for i in range(ns):
            e = hi * (_E1 * k[0, i] + _E3 * k[2, i] + _E4 * k[3, i] + _E5 * k[4, i]
                      + _E6 * k[5, i] + _E7 * k[6, i])
            sc = atol + rtol * max(abs(y[i]), abs(acc[i]))
            ssum += (e / sc) ** 2
            if not math.isfinite(k[6, i]):
                finite = False
        en = math.sqrt(ssum / ns)
        finite = finite and math.isfinite(en)
        ok = finite and en <= 1.0
        if finite:
            fac = min(max(0.9 * max(en, 1e-10) ** -0.2, 0.2), 5.0)
        else:
            fac = 0.2
        if not ok:
            fac = min(fac, 1.0)
        h = hi * fac
        if not ok:
            if hi * fac < 1e-9:
                status = _FAIL
            continue
        # accepted
        if free:  # h' = V sin(gamma) with V varying: Hermite on V s and (V s)'
            f0, f1 = y[9] * s0, acc[9] * s1
            g0, g1 = k[0, 9] * s0 + y[9] * sd0, k[6, 9] * s1 + acc[9] * sd1
            dh = 0.5 * hi * (f0 + f1) + hi * hi / 12 * (g0 - g1)
        else:
            dh = V * (0.5 * hi * (s0 + s1) + hi * hi / 12 * (sd0 - sd1))
        h1 = hgt + dh
        a0, a1 = y[0], acc[0]
        f0, f1 = k[0, 0], k[6, 0]
        am = max(a0, a1)
        sm = min(s0, s1)
        had = not math.isnan(t_rec)
        # interior points of the cubic Hermite interpolants (s = 1/4, 1/2, 3/4)
        prev = s0
        frac = math.inf
        for j in range(3):
            sf = 0.25 * (j + 1)
            h00 = 2 * sf**3 - 3 * sf**2 + 1
            h10 = sf**3 - 2 * sf**2 + sf
            h01 = -2 * sf**3 + 3 * sf**2
            h11 = sf**3 - sf**2
            am = max(am, h00 * a0 + h10 * hi * f0 + h01 * a1 + h11 * hi * f1)
            pt = h00 * s0 + h10 * hi * sd0 + h01 * s1 + h11 * hi * sd1
            sm = min(sm, pt)
            if not had and math.isinf(frac) and pt > _SIGN_TOL and prev <= _SIGN_TOL:
                frac = 0.25 * j + 0.25 * ((_SIGN_TOL - prev) / (pt - prev))
            prev = pt
        if not had and math.isinf(frac) and s1 > _SIGN_TOL and prev <= _SIGN_TOL:
            frac = 0.75 + 0.25 * ((_SIGN_TOL - prev) / (s1 - prev))
        if not had and math.isinf(frac) and s1 > _SIGN_TOL and sd1 > _SIGN_TOL:
            frac = 1.0
            if s0 > _SIGN_TOL and sd0 <= _SIGN_TOL:
                frac = (_SIGN_TOL - sd0) / (sd1 - sd0)
        fr = 1.0  # the part of the step up to t* (all of it while t* is not met)
        if had:
            s_after = min(s_after, sm)
        elif not math.isinf(frac):
            fr = min(max(frac, 0.0), 1.0)
            t_rec = t + fr * hi
            s_at = min(smin, s0 + fr * (s1 - s0))
            h_at = min(hmin, hgt + fr * dh)
            s_after = s1
        if free:
            vmax_all = max(vmax_all, acc[9])
        if not had:  # speed and load factor up to t* (the limits of the search): in
            # the step of t*, their values at t* (linear in the step), not at its end
            n_to = max(n_to, n_y + fr * (n1 - n_y))
            if free:
                vmax = max(vmax, y[9] + fr * (acc[9] - y[9]))
        if phi_level >= 0 and math.isnan(t_lvl):
            p0, p1 = abs(_bank(y)), abs(_bank(acc))
            if p1 < phi_level:
                t_lvl = t + hi - hi + hi * min(max((p0 - phi_level) / (p0 - p1), 0.0),
                                              1.0)
        # commit
        for i in range(ns):
            y[i] = acc[i]
            k[0, i] = k[6, i]
        t = t + hi
        s0, sd0 = s1, sd1
        n_y = n1
        hgt = h1
        hmin = min(hmin, h1)
        if not had:
            smin = min(smin, sm)
        amax = max(amax, am)
        nmax = max(nmax, n1)
        steps += 1
        st = _RUN
        if t >= T * (1 - 1e-12):
            st = _DONE
        if stop_at_rec and not math.isnan(t_rec):
            st = _REC
        if decide and not math.isnan(t_rec) and s_after < sg0:
            st = _REC
        if am >= alpha_stop:
            st = _STALL
        for i in range(ns):
            if not math.isfinite(acc[i]):
                st = _FAIL
        status = st
    if status == _RUN:
        status = _FAIL
    if math.isnan(t_rec):
        s_at = smin
        h_at = hmin
    e0, e1, e2, e3 = y[5], y[6], y[7], y[8]
    res[0] = status
    res[1] = t
    res[2] = t_rec
    res[3] = s_at
    res[4] = h_at
    res[5] = hmin
    res[6] = amax
    res[7] = nmax
    res[8] = s_after
    res[9] = s0
    res[10] = math.atan2(2 * (e2 * e3 + e0 * e1), e0**2 - e1**2 - e2**2 + e3**2)
    res[11] = steps
    res[12] = calls
    res[13] = vmax
    res[14] = n_to
    res[15] = vmax_all
    res[16] = t_lvl

@_jit()
def _asin(v):
    return math.asin(min(max(v, -1.0), 1.0))

@_jit()
def _verdicts(res, gamma0, phi_level, v_ne, n_lim):
    """(Eq. 21, sustained, over V_NE, over the load limit) of one run summary
    (spiralctl.criteria): a run that meets Eq. (21) only by exceeding V_NE or
    the limit load factor before t* recovers by neither criterion."""
    eq = (not math.isnan(res[2])) and res[0] != _STALL
    over_v = eq and res[13] > v_ne
    over_n = eq and not over_v and res[14] > n_lim
    eq = eq and not (over_v or over_n)
    if not (eq and res[0] == _DONE):
        return eq, False, over_v, over_n
    ph = (res[10] + math.pi) % (2 * math.pi) - math.pi
    sus = _asin(res[8]) >= gamma0 - _SIGN_TOL and (_asin(res[9]) >= -_SIGN_TOL
                                                  or abs(ph) <= phi_level)
    return eq, sus, over_v, over_n

@_jit()
def _n_between(span, spacing):
    return max(1, int(math.ceil(abs(span) / spacing - 1e-9)))

@_jit()
def _take(best, c, d, res):
    """Keep for criterion c the larger pull (more negative d) and its numbers."""
    if math.isnan(best[c, 0]) or d < best[c, 0]:
        best[c, 0] = d
        best[c, 1] = res[2]
        best[c, 2] = _asin(res[3])
        best[c, 3] = max(0.0, -res[4])
        best[c, 4] = max(0.0, -res[5])
        best[c, 5] = res[6]
        best[c, 6] = res[7]
        best[c, 7] = res[15]

@_jit()
def _probe(x9, u, de0, d, V, P, T, a_s, rtol, atol, res, flags, safe, nolaw, W):
    """One run of the stall-limit search at step `d`, to T or the stall (flags:
    fault, rhs calls). True if it does not
    stall; its summary is then kept in `safe` (the latest safe run: at the end
    of either search, that of the stall-limit step). The verdicts of the
    search's runs are not kept: the steps judged are the stall-limit step and
    the admissible grid below it, the same whichever search found the limit."""
    u[0] = de0 + d
    integrate(x9, u, V, P, T, a_s, False, rtol, atol, 0.01, 0.5, 20000, res, False, 0.0,
              nolaw, -1.0, W)
    flags[1] += res[12]
    if res[0] == _FAIL:
        flags[0] = 1.0
    if res[0] == _DONE:
        for i in range(res.shape[0]):
            safe[i] = res[i]
        return True
    return False

@_jit()
def classify_one(x9, de0, da0, dr0, V, P, gamma0, T, a_s, a_none, dT, step_tol,
                 step_spacing, rtol, atol, phi_level, want_sus, v_ne, n_lim, guess, out,
                 W):
    """The search of spiralctl.recovery.classify_cells for one trimmed cell
    (the sustained verdict only if `want_sus`; its class is then -1); `guess`
    is a stall-limit step to start from [rad] (NaN: none). ``W``: the work
    array, shape WORK (rows 0-8 integrate's, then the views below)."""
    res = W[9]  # the summary of the last run
    u = W[10]  # the controls (3)
    flags = W[11, :2]  # the search's runs: a fault, their rhs calls
    best = W[12:14]  # per criterion: the best step and its numbers (8)
    cls = W[14, :2]  # per criterion: the class code (-1: not yet known)
    limit = W[14, 2:4]  # per criterion: the stall-limited step
    nolaw = W[15, :0]  # no controller: the controls are u
    safe = W[15]  # the summary of the search's latest safe run (see _probe)
    for i in range(2):
        flags[i] = 0.0
    u[1], u[2] = da0, dr0
    over_v, over_n = False, False
    for c in range(2):
        for j in range(8):
            best[c, j] = math.nan
        cls[c] = -1
        limit[c] = math.nan
    early = False  # the best run of Eq. (21) stopped early (numbers over [0, t_end])
    sg0 = math.sin(gamma0 - _SIGN_TOL)  # (a run below it has failed the sustained bound)
    if not want_sus:
        cls[1] = _NOT_C  # not asked: runs may stop at t*
    stop_t = not want_sus
    fault = False
    calls = 0.0
    ds = math.nan
    stall_reachable = False
    if not dT < 0:
        cls[0] = _NOT_C
        cls[1] = _NOT_C
        ds = 0.0
    else:
        # the full travel, then the stall-limit search: runs to T or the stall
        if _probe(x9, u, de0, dT, V, P, T, a_s, rtol, atol, res, flags, safe, nolaw, W):
            ds = dT
        else:
            stall_reachable = True
            # The stall limit on the grid dT j / N (N = 2^k, the grid of a
            # bisection of [0, dT] to step_tol): the largest safe j, j = 0 safe
            # and j = N not. From a guess (the neighbouring cell's limit), a
            # search that widens 1, 2, 4, ... steps from it brackets the limit,
            # then halving; without one, plain halving of [0, N]. Both end on
            # the same j wherever safety is monotone in the pull.
            N = 1
            while abs(dT) / N > step_tol:
                N *= 2
            jl, jh = 0, N
            if guess < 0 and guess > dT and N > 2:
                j0 = min(max(int(round(guess / dT * N)), 1), N - 1)
                if _probe(x9, u, de0, dT * (j0 / N), V, P, T, a_s, rtol, atol, res, flags,
                          safe, nolaw, W):
                    jl, w = j0, 1
                    while jl + w < jh:
                        j = jl + w
                        if _probe(x9, u, de0, dT * (j / N), V, P, T, a_s, rtol, atol,
                                  res, flags, safe, nolaw, W):
                            jl, w = j, 2 * w
                        else:
                            jh = j
                            break
                else:
                    jh, w = j0, 1
                    while jh - w > jl:
                        j = jh - w
                        if _probe(x9, u, de0, dT * (j / N), V, P, T, a_s, rtol, atol,
                                  res, flags, safe, nolaw, W):
                            jl = j
                            break
                        jh, w = j, 2 * w
            while jh - jl > 1:
                j = (jl + jh) // 2
                if _probe(x9, u, de0, dT * (j / N), V, P, T, a_s, rtol, atol, res, flags,
                          safe, nolaw, W):
                    jl = j
                else:
                    jh = j
            ds = dT * (jl / N)
        calls += flags[1]
        fault = flags[0] > 0
        if ds < 0:
            # the stall-limit step, judged on its run of the search (the latest safe one)
            eq, sus, over_v, over_n = _verdicts(safe, gamma0, phi_level, v_ne, n_lim)
            if eq:
                _take(best, 0, ds, safe)
            if sus:
                _take(best, 1, ds, safe)
            # the admissible grid ds k / m, the largest pull first: the first that
            # meets a criterion is its best among the grid (the stall-limit step may
            # already be better); runs stop once both verdicts are known
            m = _n_between(ds, step_spacing)
            for kk in range(m - 1, 0, -1):
                d = ds * kk / m
                need0 = math.isnan(best[0, 0]) or d < best[0, 0]
                need1 = want_sus and (math.isnan(best[1, 0]) or d < best[1, 0])
                if not (need0 or need1):
                    break
                u[0] = de0 + d
                integrate(x9, u, V, P, T, a_s, stop_t, rtol, atol, 0.01, 0.5, 20000, res,
                          want_sus, sg0, nolaw, -1.0, W)
                calls += res[12]
                eq, sus, ov, on = _verdicts(res, gamma0, phi_level, v_ne, n_lim)
                over_v, over_n = over_v or ov, over_n or on
                if eq and need0:
                    _take(best, 0, d, res)
                    early = res[0] == _REC
                if sus and need1:
                    _take(best, 1, d, res)
                if math.isnan(res[2]) and res[0] == _FAIL:
                    fault = True
        for c in range(2):
            if cls[c] >= 0:
                continue
            if not math.isnan(best[c, 0]):
                cls[c] = _REC_C
            elif over_v:
                cls[c] = _OVERSPEED_C
            elif over_n:
                cls[c] = _OVERSTRESS_C
            elif fault:
                cls[c] = _FAULT_C
            elif not stall_reachable:
                cls[c] = _NOT_C
        if cls[0] < 0 or cls[1] < 0:
            m = _n_between(dT - ds, step_spacing)
            wfault = False
            for kk in range(1, m + 1):
                d = ds + (dT - ds) * kk / m
                u[0] = de0 + d
                integrate(x9, u, V, P, T, a_none, stop_t, rtol, atol, 0.01, 0.5, 20000,
                          res, want_sus, sg0, nolaw, -1.0, W)
                calls += res[12]
                eq, sus, ov, on = _verdicts(res, gamma0, phi_level, v_ne, n_lim)
                over_v, over_n = over_v or ov, over_n or on
                if cls[0] < 0 and eq and math.isnan(limit[0]):
                    limit[0] = d
                if cls[1] < 0 and sus and math.isnan(limit[1]):
                    limit[1] = d
                if math.isnan(res[2]) and res[0] == _FAIL:
                    wfault = True
                if ((cls[0] >= 0 or not math.isnan(limit[0]))
                        and (cls[1] >= 0 or not math.isnan(limit[1]))):
                    break
            for c in range(2):
                if cls[c] < 0:
                    if not math.isnan(limit[c]):
                        cls[c] = _STALL_LIM_C
                    elif wfault:
                        cls[c] = _FAULT_C
                    else:
                        cls[c] = _NOT_C
            if wfault:
                fault = True
    if cls[0] == _REC_C and early:
        # the whole run of the reported step: its height lost and peaks over [0, T]
        u[0] = de0 + best[0, 0]
        integrate(x9, u, V, P, T, a_s, False, rtol, atol, 0.01, 0.5, 20000, res, False, 0.0,
                  nolaw, -1.0, W)
        calls += res[12]
        best[0, 4] = max(0.0, -res[5])
        best[0, 5] = res[6]
        best[0, 6] = res[7]
        best[0, 7] = res[15]
    # 0-1 classes, 2 ds, 3 fault, 4 calls, then per criterion (5.., 13..):
    # d (or the stall-limit step), t*, gamma min, height lost, height lost total,
    # alpha max, load factor max, speed max
    out[0] = cls[0]
    out[1] = cls[1] if want_sus else -1
    out[2] = ds
    out[3] = 1.0 if fault else 0.0
    out[4] = calls
    for c in range(2):
        o = 5 + 8 * c
        for j in range(8):
            out[o + j] = best[c, j] if cls[c] == _REC_C else math.nan
        if cls[c] == _STALL_LIM_C:
            out[o] = limit[c]

@_jit(nogil=True)
def _classify_range(X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol, step_spacing,
                    rtol, atol, phi_level, want_sus, v_ne, n_lim, seed, out, lo, hi, W):
    """Cells lo..hi-1 (without the GIL: the threads of classify_chunk run it).
    A cell with `seed` set starts its stall-limit search from the limit of the
    cell before it; a block never begins inside such a chain (see
    _blocks), so the result does not depend on the blocks or the threads.
    ``W``: a work array of shape WORK, the thread's own."""
    for i in range(lo, hi):
        guess = math.nan
        if seed[i] > 0 and i > lo:
            guess = out[i - 1, 2]
        classify_one(X9[i], U0[i, 0], U0[i, 1], U0[i, 2], V[i], P[i], gamma0[i], T, a_s,
                     a_none, dT[i], step_tol, step_spacing, rtol, atol, phi_level,
                     want_sus, v_ne, n_lim, guess, out[i], W)


@_jit(nogil=True)
def _fly_range(X, V, P, C, T, a_s, rtol, atol, h_max, phi_level, out, lo, hi, W):
    """Responses lo..hi-1 of fly_chunk (without the GIL, as _classify_range;
    ``W``: a work array of shape WORK)."""
    u = W[10]  # (integrate sets it to the servo positions at every stage)
    for i in range(lo, hi):
        integrate(X[i], u, V[i], P[i], T, a_s, False, rtol, atol, 0.01, h_max, 20000,
                  out[i], False, 0.0, C[i], phi_level, W)




@_jit()
def _max_abs(R):
    """max |R_i| of the 7 trim residuals; NaN if one is NaN (as numpy's max)."""
    m = 0.0
    for i in range(7):
        a = abs(R[i])
        if math.isnan(a):
            return math.nan
        m = max(m, a)
    return m

@_jit()
def _lu_solve(A, x):
    """x := A^-1 x for the 7 x 7 trim Jacobian A (overwritten): Gaussian
    elimination with partial pivoting, the algorithm of LAPACK's dgesv, which
    numpy.linalg.solve calls (the kernel's code calls no library but the C
    library's mathematics: see the module). False if a pivot is zero (A
    singular: numpy raises LinAlgError)."""
    n = 7
    for k in range(n):
        p = k
        m = abs(A[k, k])
        for i in range(k + 1, n):
            if abs(A[i, k]) > m:
                p, m = i, abs(A[i, k])
        if m == 0.0:
            return False
        if p != k:
            for j in range(n):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            f = A[i, k] / A[k, k]
            for j in range(k + 1, n):
                A[i, j] -= f * A[k, j]
            x[i] -= f * x[k]
    for k in range(n - 1, -1, -1):
        t = x[k]
        for j in range(k + 1, n):
            t -= A[k, j] * x[j]
        x[k] = t / A[k, k]
    return True

@_jit()
def _trim_one(z, phi0, gamma0, V, P, tol, max_iter, W):
    """The damped Newton solve of spiralctl.trim.solve_trim for one cell: `z`
    (the 7 unknowns) from its starting point to the solution, in place;
    returns the max abs residual. Each iteration: the Newton step, halved (up
    to 15 times) until the residual falls; a cell whose step does not make it
    fall (or is not finite) stops there, as its next iterations in
    solve_trim would repeat the same step. ``W``: rows 0-6 the Jacobian,
    7 the residual, 8 the step, 9 the trial point, 10 its residual."""
    J = W[0:7]
    R, step, trial, Rt = W[7], W[8], W[9], W[10]
    r = _trim_res(z, phi0, gamma0, V, P)
    for i in range(7):
        R[i] = r[i]
    res = _max_abs(R)
    for _ in range(max_iter):
        if res < tol:
            break
        jt = _trim_jac(z, phi0, gamma0, V, P)
        fin = True
        for i in range(7):
            step[i] = R[i]
            fin = fin and math.isfinite(R[i])
            for j in range(7):
                J[i, j] = jt[7 * i + j]
                fin = fin and math.isfinite(J[i, j])
        if not (fin and _lu_solve(J, step)):
            break  # no step: solve_trim's line search would find no fall
        lam = 1.0
        taken = False
        for _ls in range(15):
            for i in range(7):
                trial[i] = z[i] - lam * step[i]
            rt = _trim_res(trial, phi0, gamma0, V, P)
            for i in range(7):
                Rt[i] = rt[i]
            tres = _max_abs(Rt)
            if math.isfinite(tres) and not tres >= res:
                for i in range(7):
                    z[i] = trial[i]
                    R[i] = Rt[i]
                res = tres
                taken = True
                break
            lam = lam / 2
        if not taken:
            break
    return res

@_jit(nogil=True)
def _trim_range(Z, phi0, gamma0, V, P, tol, max_iter, res, lo, hi, W):
    """Trims lo..hi-1 of kernel.solve_trims (without the GIL): row Z[i], the
    cell's 7 unknowns, from its starting point to its solution; res[i] its
    max abs residual. ``W``: a work array of shape WORK."""
    for i in range(lo, hi):
        res[i] = _trim_one(Z[i], phi0[i], gamma0[i], V[i], P[i], tol, max_iter, W)


#: The one signature of each compiled entry (see :func:`compile_kernel`).
_A1, _A2 = "float64[::1]", "float64[:, ::1]"
_INTEGRATE_SIG = (f"void({_A1}, {_A1}, float64, {_A1}, float64, float64, boolean, float64, "
                  f"float64, float64, float64, int64, {_A1}, boolean, float64, {_A1}, float64, "
                  f"{_A2})")
CLASSIFY_SIG = (f"void({_A2}, {_A2}, {_A1}, {_A2}, {_A1}, float64, float64, float64, {_A1}, "
                f"float64, float64, float64, float64, float64, boolean, float64, float64, "
                f"{_A1}, {_A2}, int64, int64, {_A2})")
FLY_SIG = (f"void({_A2}, {_A1}, {_A2}, {_A2}, float64, float64, float64, float64, float64, "
           f"float64, {_A2}, int64, int64, {_A2})")
TRIM_SIG = (f"void({_A2}, {_A1}, {_A1}, {_A1}, {_A2}, float64, int64, {_A1}, int64, int64, "
            f"{_A2})")
_COMPILED = [False]


def compile_kernel():
    """Compile (or load from numba's cache) the kernel, once per process.

    Each entry gets its one signature, and no other: the literal constants
    of the integrator's call sites (``False``, ``20000``) would otherwise each
    compile a variant. The whole is done under the kernel's compile lock.
    Returns the two entries, :func:`_classify_range` and :func:`_fly_range`."""
    if not _COMPILED[0]:
        # (numba's cache, its files shared by processes, is what the lock guards)
        with _compile_lock() if _CACHE else contextlib.nullcontext():
            for f, sig in ((integrate, _INTEGRATE_SIG), (_classify_range, CLASSIFY_SIG),
                           (_fly_range, FLY_SIG), (_trim_range, TRIM_SIG)):
                if not f.signatures:
                    f.compile(sig)
                f.disable_compile()
        _COMPILED[0] = True
    return _classify_range, _fly_range
