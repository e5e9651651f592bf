"""The kernel's compiled code: numba functions of the map search, the law's flights, the trims.

:mod:`spiralctl.maps.kernel` is the interface (inputs, threads); this module is
the code itself, compiled by numba on first use (each entry with its one
signature, :func:`entry`) and kept in numba's own cache (``cache=True``) in
a private folder of the user's (:func:`spiralctl.cache_dir.numba_cache`,
chosen before numba is imported). See ``docs/kernel.rst``. It allocates no
memory: every work array comes from the caller.
"""

from __future__ import annotations

import contextlib
import math
import os
import threading
from functools import partial

from .. import cache_dir as _cache_dir
from ..codes import (COMPLETED, DECIDED, FAILED, NOT_RECOVERED, NUMERICAL_FAULT, OUT_CALLS,
                    OUT_CLASS_EQ21, OUT_CLASS_SUSTAINED, OUT_FAULT, OUT_STALL_STEP, OUT_VERDICT,
                    OVERSPEED, OVERSTRESS, RECOVERED, RES_ALPHA_MAX, RES_CALLS,
                    RES_HEIGHT_AT_T_STAR, RES_HEIGHT_MIN, RES_N_MAX, RES_N_MAX_TO_T_STAR,
                    RES_PHI_END, RES_SIN_GAMMA_AFTER, RES_SIN_GAMMA_END, RES_SIN_GAMMA_MIN,
                    RES_STATUS, RES_STEPS, RES_T_END, RES_T_LEVEL, RES_T_STAR, RES_V_MAX,
                    RES_V_MAX_TO_T_STAR, RUNNING, STALL_LIMITED, STALLED, V_ALPHA_MAX,
                    V_GAMMA_MIN, V_HEIGHT, V_HEIGHT_TOTAL, V_N_MAX, V_STEP, V_T_STAR, V_V_MAX,
                    VERDICT_WIDTH)
from ..law import rates as _rates
from ..law.rates import (CLOCK as _CLOCK, CONTROLLER as _CONTROLLER, N_STATES as _N_STATES,
                         PHI0 as _PHI0, PILOT as _PILOT, T_ENGAGE as _T_ENGAGE)
from ._kernel_build import (compile_lock, compiling_elsewhere, cores, lane_layout, sources_digest,
                            vector_math)

# A profile build (benchmarks/bench_parts.py sets SPIRALCTL_KERNEL_PROFILE=1 in
# a process of its own): the lane search adds the processor's cycle counts of
# its parts to F[_LANE_FLAT + k] (an F longer by _N_PARTS); off (every other
# use), its branches are constant and compiled away. It is never cached.
_PARTS = os.environ.get("SPIRALCTL_KERNEL_PROFILE", "") == "1"
# numba's cache folder is chosen before numba is imported (it reads it once).
_CACHE = not _PARTS and _cache_dir.numba_cache(sources_digest())
#: The folder of numba's cache of the kernel, or None (compiled in each process).
CACHE_FOLDER = os.environ.get("NUMBA_CACHE_DIR") if _CACHE else None

import numba  # noqa: E402 - after the cache folder is chosen
from numba import njit  # noqa: E402

from ..model import generated_scalar as _gs  # noqa: E402
from ..model import generated_scalar_free as _gsf  # noqa: E402

# numpy's error model: a division by zero gives inf or NaN (which the integrator
# turns into a numerical fault) instead of raising; without the check behind
# every division, the model's sin and cos of one angle also merge into one
# sincos call: the right-hand side costs about 40 % less. Fused multiply-adds
# ("contract", the one fast-math flag: no reassociation, NaN and infinities kept):
# the map about 2.5 % faster, its classes and steps the same bits, t* and the
# heights within 3.5e-11 (docs/kernel.rst).
# (numba's cache does not tell these options apart: the cache folder's name is
# a digest of this file, so a change of them compiles afresh.)
#: numba's options of every kernel function (and cache=True).
JIT_OPTIONS = {"error_model": "numpy", "fastmath": {"contract"}}
# Only the entries are cached (_entry_jit). A function numba loads from its cache
# is machine code: another function compiled later that calls it links to it
# and cannot inline it, so its code (and its last bits: the fused multiply-adds
# LLVM forms across the call) would depend on which entries the cache held
# when it was compiled. Uncached, every callee is compiled from its IR within
# the entry that calls it, the same code whatever the cache holds.
_jit = partial(njit, cache=False, **JIT_OPTIONS)
_entry_jit = partial(njit, cache=_CACHE, **JIT_OPTIONS)

_rhs = _jit()(_gs.rhs_q)
_outputs = _jit()(_gs.outputs_q)
# The speed-free model (10 states, V last; its parameters carry drag and thrust).
_rhs_f = _jit()(_gsf.rhs_q)
_outputs_f = _jit()(_gsf.outputs_q)
_rhs_out = _jit()(_gs.rhs_outputs_q)
_rhs_out_f = _jit()(_gsf.rhs_outputs_q)
# Their lane forms (LANES trajectories at once; the lane search below), and the
# sines and cosines they read: four lanes a call of the C library's vector
# mathematics where the process has it (kernel.vector_math; numba's target
# must then be this host, whose registers carry the four), else one by one.
_rhs_lanes = _jit()(_gs.rhs_lanes)  # (benchmarks/bench_lanes.py's)
_rhs_out_lanes = _jit()(_gs.rhs_outputs_lanes)
# (rhs_lanes, its derivatives to the rows of the integrator's stages 1-5: the
# lane search's, which copies none)
_rhs_k1, _rhs_k2, _rhs_k3, _rhs_k4, _rhs_k5 = (
    _jit()(f) for f in (_gs.rhs_lanes_k1, _gs.rhs_lanes_k2, _gs.rhs_lanes_k3,
                        _gs.rhs_lanes_k4, _gs.rhs_lanes_k5))
_VECTOR_TRIG = bool(vector_math()) and numba.config.CPU_NAME in (None, "host")


def _declare(module, fnty, name):
    """The function `name` of LLVM module `module`, declared if it is not yet."""
    from llvmlite import ir

    return module.globals.get(name) or ir.Function(module, fnty, name)


def _address_intrinsic(n_ptr, n_vec, ret, body):
    """A numba intrinsic f(addr, i_1, ..., i_n): `addr` the address of a float64
    array's data (``a.ctypes.data``), the i's element offsets in it; `body`
    (builder, [pointer to element i_k]) emits the code and returns a value of
    numba type `ret`. Only numba's public extension API and llvmlite's IR."""
    from llvmlite import ir
    from numba.extending import intrinsic

    ptr = ir.VectorType(ir.DoubleType(), n_vec).as_pointer() if n_vec else \
        ir.DoubleType().as_pointer()

    def codegen(context, builder, signature, args):
        base = builder.inttoptr(args[0], ir.DoubleType().as_pointer())
        ptrs = [builder.bitcast(builder.gep(base, [i]), ptr) for i in args[1:]]
        return body(builder, ptrs)

    def typer(typingctx, addr, *offsets):
        return ret(addr, *offsets), codegen

    if n_ptr == 1:
        return intrinsic(lambda typingctx, addr, i: typer(typingctx, addr, i))
    if n_ptr == 2:
        return intrinsic(lambda typingctx, addr, i, j: typer(typingctx, addr, i, j))
    return intrinsic(lambda typingctx, addr, i, j, k: typer(typingctx, addr, i, j, k))


def _vector_call(name, n_in=1):
    """A numba intrinsic f(addr, src, dst) (n_in 1) or f(addr, x, y, dst) (n_in 2)
    on the float64 array Z at addr (Z.ctypes.data): Z[dst:dst + 4] =
    name(Z[src:src + 4], ...), one call of libmvec's AVX2 variant `name`
    (four float64 in a ymm register for each argument); returns 0."""
    from llvmlite import ir
    from numba import types

    vty = ir.VectorType(ir.DoubleType(), 4)

    def body(builder, ptrs):
        *srcs, d = ptrs
        fn = _declare(builder.module, ir.FunctionType(vty, [vty] * n_in), name)
        builder.store(builder.call(fn, [builder.load(p, align=8) for p in srcs]), d, align=8)
        return ir.Constant(ir.IntType(64), 0)

    return _address_intrinsic(n_in + 1, 4, types.int64, body)


if _VECTOR_TRIG:
    # (separate calls of sin and cos: libmvec's sincos, which takes the lanes'
    # addresses of its results, measured slower than the two)
    _vsin4, _vcos4 = _vector_call("_ZGVdN4v_sin"), _vector_call("_ZGVdN4v_cos")
    _SIN_ROWS, _COS_ROWS = _gs.LANE_SIN, _gs.LANE_COS

    @_jit()
    def _trig_lanes(Z):
        """The rows of the sines and cosines of the lane forms, by libmvec."""
        for k in range(len(_SIN_ROWS)):
            _vsin4(Z.ctypes.data, _SIN_ROWS[k][0] * 4, _SIN_ROWS[k][1] * 4)
        for k in range(len(_COS_ROWS)):
            _vcos4(Z.ctypes.data, _COS_ROWS[k][0] * 4, _COS_ROWS[k][1] * 4)

    _vpow4 = _vector_call("_ZGVdN4vv_pow", 2)

    @_jit()
    def _step_factors(F):
        """max(norm, 1e-10) ** -0.2 of the lanes' error norms, by libmvec."""
        for l in range(_LANES):
            F[_LN + 4 + l] = max(F[_LN + l], 1e-10)
        _vpow4(F.ctypes.data, _LN + 4, _LN + 8, _LN + 4)
else:
    _trig_lanes = _jit()(_gs.trig_lanes)

    @_jit()
    def _step_factors(F):
        """max(norm, 1e-10) ** -0.2 of the lanes' error norms."""
        for l in range(_LANES):
            F[_LN + 4 + l] = max(F[_LN + l], 1e-10) ** F[_LN + 8 + l]

#: The parts of a profile build (_PARTS), in the order of F[_LANE_FLAT + k].
PARTS = ("step sizes", "stage arguments", "sines and cosines", "right-hand side",
         "error norms and step factors", "step ends", "run ends and search")
_N_PARTS = len(PARTS)


def _cycle_counter():
    """A numba intrinsic: the processor's cycle counter (llvm.readcyclecounter)."""
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def cycles(typingctx):
        def codegen(context, builder, signature, args):
            fn = _declare(builder.module, ir.FunctionType(ir.IntType(64), []),
                          "llvm.readcyclecounter")
            return builder.call(fn, [])
        return types.int64(), codegen
    return cycles


_cycles = _cycle_counter()


def _atomic_take():
    """A numba intrinsic take(addr, 0): A[0] += 1 atomically for the float64
    array A at addr (A.ctypes.data), returning the value before (llvm
    atomicrmw fadd, sequentially consistent): the threads of a lane search
    take their chains from one list through one counter."""
    from llvmlite import ir
    from numba import types

    def body(builder, ptrs):
        return builder.atomic_rmw("fadd", ptrs[0], ir.Constant(ir.DoubleType(), 1.0), "seq_cst")

    return _address_intrinsic(1, 0, types.float64, body)


_take_chain = _atomic_take()


@_jit(inline="always")
def _part(F, k, c0):
    """(A profile build) the cycles since the count c0 added to part k; the count now."""
    c = _cycles()
    F[_LANE_FLAT + k] += c - c0
    return c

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

# The recovery law's and the sequenced pilot's arithmetic (spiralctl.law.rates, one
# definition each, which the one-flight controllers run as plain Python).
_law = _jit()(_rates.law_rates)
_pilot = _jit()(_rates.pilot_rates)


@_jit()
def _law_rates(k, s, z, nq, C):
    """k[s, nq:] = the rates of the controller's states at the state z (airframe,
    then the controller's): the recovery law (servo positions, alpha-error
    integral) or the sequenced pilot (surface positions), as C[CONTROLLER]
    says; C: its law vector (spiralctl.law.rates names the slots). With a clock
    (C[CLOCK] = 1, the last state, running at 1) the controller engages at
    t = C[T_ENGAGE]: before, the surfaces are held."""
    alpha, beta, p, q, r = z[0], z[1], z[2], z[3], z[4]
    e0, e1, e2, e3 = z[5], z[6], z[7], z[8]
    n2 = e0**2 + e1**2 + e2**2 + e3**2
    phi = _bank(z)
    theta = math.asin(min(max(-2 * (e1 * e3 - e0 * e2) / n2, -1.0), 1.0))
    nc = int(C[_N_STATES])
    if C[_CONTROLLER] == _PILOT:
        g = _pilot(alpha, beta, p, q, r, phi, theta, z[nq], z[nq + 1], z[nq + 2],
                   delta_e0=C[_rates.P_DELTA_E0], delta_a0=C[_rates.P_DELTA_A0],
                   delta_r0=C[_rates.P_DELTA_R0], alpha0=C[_rates.P_ALPHA0],
                   q0=C[_rates.P_Q0], alpha_level=C[_rates.P_ALPHA_LEVEL],
                   alpha_max=C[_rates.P_ALPHA_MAX], k_phi=C[_rates.P_K_PHI],
                   p_max=C[_rates.P_P_MAX], L_p=C[_rates.P_L_P], L_da=C[_rates.P_L_DA],
                   k_p=C[_rates.P_K_P], N_dr=C[_rates.P_N_DR], k_beta=C[_rates.P_K_BETA],
                   k_gamma=C[_rates.P_K_GAMMA], gamma_ref=C[_rates.P_GAMMA_REF],
                   k_ff=C[_rates.P_K_FF], k_alpha=C[_rates.P_K_ALPHA], k_q=C[_rates.P_K_Q],
                   phi_pull_full=C[_rates.P_PHI_PULL_FULL],
                   phi_pull_none=C[_rates.P_PHI_PULL_NONE], tau_nm=C[_rates.P_TAU_NM],
                   delta_e_min=C[_rates.P_DELTA_E_MIN], delta_a_min=C[_rates.P_DELTA_A_MIN],
                   delta_r_min=C[_rates.P_DELTA_R_MIN], delta_e_max=C[_rates.P_DELTA_E_MAX],
                   delta_a_max=C[_rates.P_DELTA_A_MAX], delta_r_max=C[_rates.P_DELTA_R_MAX],
                   rate_max=C[_rates.P_RATE_MAX])
        k[s, nq], k[s, nq + 1], k[s, nq + 2] = g[0], g[1], g[2]
    else:
        f = _law(alpha, beta, p, q, r, phi, theta, z[nq], z[nq + 1], z[nq + 2], z[nq + 3],
                 alpha0=C[_rates.ALPHA0], q0=C[_rates.Q0], delta_e0=C[_rates.DELTA_E0],
                 alpha_level=C[_rates.ALPHA_LEVEL], k_gamma=C[_rates.K_GAMMA],
                 gamma_ref=C[_rates.GAMMA_REF], alpha_pull=C[_rates.ALPHA_PULL],
                 phi_pull_full=C[_rates.PHI_PULL_FULL],
                 phi_pull_none=C[_rates.PHI_PULL_NONE], k_a_beta=C[_rates.K_A_BETA],
                 k_a_p=C[_rates.K_A_P], k_a_r=C[_rates.K_A_R], k_a_phi=C[_rates.K_A_PHI],
                 k_r_beta=C[_rates.K_R_BETA], k_r_p=C[_rates.K_R_P], k_r_r=C[_rates.K_R_R],
                 k_r_phi=C[_rates.K_R_PHI], k_alpha=C[_rates.K_ALPHA], k_q=C[_rates.K_Q],
                 k_z=C[_rates.K_Z], k_ff=C[_rates.K_FF], delta_e_min=C[_rates.DELTA_E_MIN],
                 delta_a_min=C[_rates.DELTA_A_MIN], delta_r_min=C[_rates.DELTA_R_MIN],
                 delta_e_max=C[_rates.DELTA_E_MAX], delta_a_max=C[_rates.DELTA_A_MAX],
                 delta_r_max=C[_rates.DELTA_R_MAX], rate_max=C[_rates.RATE_MAX],
                 tau=C[_rates.TAU], tau_aw=C[_rates.TAU_AW])
        k[s, nq], k[s, nq + 1], k[s, nq + 2], k[s, nq + 3] = f[0], f[1], f[2], f[3]
    if C[_CLOCK] == 1.0:  # engaged at t = C[T_ENGAGE]: the clock z[nq + nc] runs at 1
        if z[nq + nc] < C[_T_ENGAGE]:
            for i in range(nc):
                k[s, nq + i] = 0.0
        k[s, nq + nc] = 1.0


# (a call, not inlined by numba: inlined at each of its two call sites, it was typed
# twice, 8 s more of the first compilation, for no measurable speed)
@_jit()
def _events(a0, a1, f0, f1, s0, s1, sd0, sd1, hi, had):
    """The events of one accepted step from its ends (alpha a, its rate f;
    sin(gamma) s, its rate sd; the step hi): the largest alpha and the
    smallest sin(gamma) over the step, the ends and the interior points of
    their cubic Hermite interpolants (at 1/4, 1/2, 3/4 of the step), and,
    while t* is not met (not `had`), the fraction of the step at which
    Eq. (21) is met (inf: not in this step)."""
    am = max(a0, a1)
    sm = min(s0, s1)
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
    return am, sm, frac

@_jit(inline="always")
def _stage_arg(acc, y, k, hi, stage, ns):
    """acc = the argument of Dormand-Prince stage `stage` (1-6) from y and the
    stages before it (k)."""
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


@_jit(inline="always")
def _stage_rhs(k, stage, acc, u, V, P, free, s1, sd1, n1):
    """k[stage] = the airframe's right-hand side at acc; at the last stage (the
    new state) with its outputs, returned (else s1, sd1, n1 as given). Inlined
    into the step loop, so that the model is called there (see _stage)."""
    if stage == 6:
        if free:
            g13 = _rhs_out_f(acc, u, P)
            for i in range(10):
                k[stage, i] = g13[i]
            return g13[10], g13[11], g13[12]
        g12 = _rhs_out(acc, u, V, P)
        for i in range(9):
            k[stage, i] = g12[i]
        return g12[9], g12[10], g12[11]
    if free:
        f10 = _rhs_f(acc, u, P)
        for i in range(10):
            k[stage, i] = f10[i]
    else:
        f9 = _rhs(acc, u, V, P)
        for i in range(9):
            k[stage, i] = f9[i]
    return s1, sd1, n1


@_jit(inline="always")
def _error_norm(k, y, acc, hi, ns, rtol, atol):
    """The step's error norm (RMS of the error over atol + rtol max(|y|, |y_new|)),
    and whether the new stage's derivatives and the norm are finite."""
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
    return en, finite and math.isfinite(en)


@_jit(inline="always")
def _height_step(y, acc, k, s0, s1, sd0, sd1, hi, V, free):
    """The height gained over the step: h' = V sin(gamma), by the Hermite rule on
    sin(gamma) and its rate (with V varying, speed free, on V s and (V s)')."""
    if free:
        f0, f1 = y[9] * s0, acc[9] * s1
        g0, g1 = k[0, 9] * s0 + y[9] * sd0, k[6, 9] * s1 + acc[9] * sd1
        return 0.5 * hi * (f0 + f1) + hi * hi / 12 * (g0 - g1)
    return V * (0.5 * hi * (s0 + s1) + hi * hi / 12 * (sd0 - sd1))


@_jit(inline="always")
def _step_status(t, T, t_rec, s_after, sg0, am, alpha_stop, stop_at_rec, decide, acc, ns):
    """The run's status after an accepted step."""
    st = RUNNING
    if t >= T * (1 - 1e-12):
        st = COMPLETED
    if stop_at_rec and not math.isnan(t_rec):
        st = DECIDED
    if decide and not math.isnan(t_rec) and s_after < sg0:
        st = DECIDED
    if am >= alpha_stop:
        st = STALLED
    for i in range(ns):
        if not math.isfinite(acc[i]):
            st = FAILED
    return st


@_jit()
def integrate(y0, u, V, P, T, alpha_stop, stop_at_rec, rtol, atol, h0, h_max,
              max_steps, res, decide, sg0, C, phi_level, W):
    """One response; the summary into `res` (as BatchResult, one row).

    ``decide``: stop (status recovered) once both verdicts are known: t*
    met and sin(gamma) fallen below ``sg0`` = sin(gamma0) after it.

    ``C``: the law vector of the controller flying (the law or the pilot, see
    _law_rates; empty: none, the controls are `u`); its states (and clock)
    follow the airframe's, the controls are its surface positions, the error
    norm runs over all of it. ``phi_level`` >= 0: record the first time |phi| <
    phi_level. ``W``: the work array, shape (9, >= the state's length): rows
    0-6 the stages, 7 the state, 8 the stage argument. res: the RES_* columns
    of spiralctl.codes (t_level NaN: never, or not asked). An airframe state of
    10 values is the speed-free model's (V last; `V` unused, `P` its parameters).
    """
    nan = math.nan
    ns = y0.shape[0]
    # the controller's states (and its clock) follow the airframe's
    nc = int(C[_N_STATES] + C[_CLOCK]) if C.shape[0] else 0
    nq = ns - nc
    free = nq == 10  # the speed-free model: V is the last airframe state
    k, y, acc = W, W[7], W[8]  # (k: rows 0-6)
    y[:ns] = y0
    if nc:  # a controller flies: the controls are its surface positions
        for i in range(3):
            u[i] = y[nq + i]
        _law_rates(k, 0, y, nq, C)
    _stage(k, 0, y, u, V, P, free)
    calls = 1
    s0, sd0, n0 = _outs(y, u, V, P, free)
    vmax = y[9] if free else V  # largest speed and load factor up to t*
    # the largest speed of the whole run; the load factor at y (the outputs are
    # computed at each new state)
    vmax_all, n_to, n_y = vmax, n0, n0
    t, h, status, hgt, hmin, smin, amax, nmax = 0.0, h0, RUNNING, 0.0, 0.0, s0, y[0], n0
    t_rec = nan
    # first |phi| < phi_level (linear inside the step; phi_level < 0: not asked),
    # at t = 0 on the bank of the trim as given, C[PHI0], as integrate_batch does
    t_lvl = nan
    if phi_level >= 0 and (abs(C[_PHI0]) if nc else abs(_bank(y))) < phi_level:
        t_lvl = 0.0
    s_at, h_at, s_after, steps = nan, nan, nan, 0
    if s0 > _SIGN_TOL and sd0 > _SIGN_TOL:
        t_rec, s_at, h_at, s_after = 0.0, s0, 0.0, s0
        if stop_at_rec:
            status = DECIDED
    for i in range(ns):
        if not math.isfinite(k[0, i]):
            status = FAILED
    it, s1, sd1, n1 = 0, s0, sd0, n0  # (the outputs at the new state: of the last stage)
    while status == RUNNING and it < max_steps:
        it += 1
        hi = min(min(h, h_max), T - t)
        for stage in range(1, 7):
            # (one loop over the stages, so that the model is called at one place)
            _stage_arg(acc, y, k, hi, stage, ns)
            if nc:
                for i in range(3):
                    u[i] = acc[nq + i]
                _law_rates(k, stage, acc, nq, C)
            s1, sd1, n1 = _stage_rhs(k, stage, acc, u, V, P, free, s1, sd1, n1)
        calls += 6
        en, finite = _error_norm(k, y, acc, hi, ns, rtol, atol)
        ok = finite and en <= 1.0
        fac = min(max(0.9 * max(en, 1e-10) ** -0.2, 0.2), 5.0) if finite else 0.2
        if not ok:
            fac = min(fac, 1.0)
        h = hi * fac
        if not ok:
            status = FAILED if hi * fac < 1e-9 else status
            continue
        # accepted
        dh = _height_step(y, acc, k, s0, s1, sd0, sd1, hi, V, free)
        h1 = hgt + dh
        had = not math.isnan(t_rec)
        am, sm, frac = _events(y[0], acc[0], k[0, 0], k[6, 0], s0, s1, sd0, sd1, hi, had)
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
        t, s0, sd0, n_y, hgt, hmin = t + hi, s1, sd1, n1, h1, min(hmin, h1)
        if not had:
            smin = min(smin, sm)
        amax, nmax, steps = max(amax, am), max(nmax, n1), steps + 1
        status = _step_status(t, T, t_rec, s_after, sg0, am, alpha_stop, stop_at_rec, decide,
                              acc, ns)
    if status == RUNNING:
        status = FAILED
    if math.isnan(t_rec):
        s_at, h_at = smin, hmin
    res[RES_STATUS], res[RES_T_END], res[RES_T_STAR] = status, t, t_rec
    res[RES_SIN_GAMMA_MIN], res[RES_HEIGHT_AT_T_STAR], res[RES_HEIGHT_MIN] = s_at, h_at, hmin
    res[RES_ALPHA_MAX], res[RES_N_MAX], res[RES_SIN_GAMMA_AFTER] = amax, nmax, s_after
    res[RES_SIN_GAMMA_END], res[RES_PHI_END] = s0, _bank(y)
    res[RES_STEPS], res[RES_CALLS] = steps, calls
    res[RES_V_MAX_TO_T_STAR], res[RES_N_MAX_TO_T_STAR], res[RES_V_MAX] = vmax, n_to, vmax_all
    res[RES_T_LEVEL] = t_lvl

@_jit()
def _asin(v):
    return math.asin(min(max(v, -1.0), 1.0))

@_jit()
def _verdicts(res, gamma0, phi_level, v_ne, n_lim):
    """(Eq. 21, sustained, over V_NE, over the load limit) of one run summary
    (spiralctl.criteria): a run that meets Eq. (21) only by exceeding V_NE or
    the limit load factor before t* recovers by neither criterion."""
    eq = (not math.isnan(res[RES_T_STAR])) and res[RES_STATUS] != STALLED
    over_v = eq and res[RES_V_MAX_TO_T_STAR] > v_ne
    over_n = eq and not over_v and res[RES_N_MAX_TO_T_STAR] > n_lim
    eq = eq and not (over_v or over_n)
    if not (eq and res[RES_STATUS] == COMPLETED):
        return eq, False, over_v, over_n
    ph = (res[RES_PHI_END] + math.pi) % (2 * math.pi) - math.pi
    sus = _asin(res[RES_SIN_GAMMA_AFTER]) >= gamma0 - _SIGN_TOL and (_asin(res[RES_SIN_GAMMA_END]) >= -_SIGN_TOL
                                                  or abs(ph) <= phi_level)
    return eq, sus, over_v, over_n

@_jit()
def _n_between(span, spacing):
    return max(1, int(math.ceil(abs(span) / spacing - 1e-9)))

@_jit()
def _take(best, c, d, res):
    """Keep for criterion c the larger pull (more negative d) and its numbers."""
    if math.isnan(best[c, V_STEP]) or d < best[c, V_STEP]:
        best[c, V_STEP] = d
        best[c, V_T_STAR] = res[RES_T_STAR]
        best[c, V_GAMMA_MIN] = _asin(res[RES_SIN_GAMMA_MIN])
        best[c, V_HEIGHT] = max(0.0, -res[RES_HEIGHT_AT_T_STAR])
        best[c, V_HEIGHT_TOTAL] = max(0.0, -res[RES_HEIGHT_MIN])
        best[c, V_ALPHA_MAX] = res[RES_ALPHA_MAX]
        best[c, V_N_MAX] = res[RES_N_MAX]
        best[c, V_V_MAX] = res[RES_V_MAX]


@_jit()
def _probe_end(res, flags, safe):
    """The end of a stall-limit run (summary `res`): its calls and a fault
    into `flags`; True if it did not stall, its summary then kept in `safe`."""
    flags[1] += res[RES_CALLS]
    if res[RES_STATUS] == FAILED:
        flags[0] = 1.0
    if res[RES_STATUS] == COMPLETED:
        for i in range(res.shape[0]):
            safe[i] = res[i]
        return True
    return False


@_entry_jit(nogil=True)
def _fly_range(X, V, P, C, T, a_s, rtol, atol, h_max, phi_level, out, lo, hi, W):
    """Responses lo..hi-1 of fly_chunk (without the GIL: the threads of
    fly_chunk run it; ``W``: a work array of shape WORK)."""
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

@_entry_jit(nogil=True)
def _trim_range(Z, phi0, gamma0, V, P, tol, max_iter, res, lo, hi, W):
    """Trims lo..hi-1 of kernel.solve_trims (without the GIL): row Z[i], the
    cell's 7 unknowns, from its starting point to its solution; res[i] its
    max abs residual. ``W``: a work array of shape WORK."""
    for i in range(lo, hi):
        res[i] = _trim_one(Z[i], phi0[i], gamma0[i], V[i], P[i], tol, max_iter, W)


# ---------------------------------------------------------------------------
# The lane search: the map's search over LANES cells at once, in lockstep.
#
# The search of spiralctl.maps.recovery.recovery (the travel step, the
# stall-limit search, the admissible grid, the beyond-stall what-if) with the
# integrator of integrate, for either model without a law; LANES runs advance
# together, step by step. For the constant-speed model their right-hand sides
# are computed together by the vector units (the lane forms of
# _generated_scalar, rhs_lanes_k<s> and rhs_outputs_lanes: the same arithmetic
# as rhs_q, lane by lane, so the same numbers); for the speed-free model lane
# by lane, by rhs_q of _generated_scalar_free (V, its tenth state, in rows of
# its own). Each lane flies its own cell's runs: when a run ends, the lane's
# search (a state machine, _lane_search) picks its next run, or the lane takes
# the next cell of its chain, or the next chain. A chain's cells are searched
# in order by one lane, so that a cell's seed (the limit of the cell before
# it) does not depend on the threads or the lanes.

_LANES = _gs.LANES
_LX, _LU, _LV, _LP, _LOUT = _gs.LANE_X, _gs.LANE_U, _gs.LANE_V, _gs.LANE_P, _gs.LANE_OUT
# The lanes' flat array F (kernel.lane_layout): Z (the lane form's rows), then
# the state at the step's start (9 rows, from _LY), the stages (7 x 9 rows,
# from _LK), the step (9 rows, from _LH: each lane's repeated for every state,
# so that the stage sums run over 36 values at fixed offsets, which LLVM
# vectorises without a run-time check of overlap), the error terms (9 rows,
# from _LE), the error norm, max(norm, 1e-10)^-0.2 and -0.2 (3 rows, from
# _LN), then the speed-free model's V (10 rows, from _LFV: at the step's
# start, its 7 stage derivatives, the stage's argument, the error term); per
# lane, LW[l] (kernel.LANE_WORK, rows of 17): 0-1 the run's scalars, 2-3 the
# search's, 4 the stage's argument of the speed-free model, 9 the summary of
# the last run, 10 the controls, 11 the stall-limit runs' fault and calls,
# 12-13 the best step of each criterion with its numbers, 14 the classes and
# the stall-limited steps, 15 the summary of the latest safe run.
_LY, _LK, _LH, _LE, _LN, _LANE_FLAT = lane_layout()
_N36 = 9 * _LANES
_ZX = _LX * _LANES  # (the stage's argument, in Z)
_LFV = _LN + 3 * _LANES
_FV_Y, _FV_K, _FV_X, _FV_E = (_LFV, _LFV + _LANES, _LFV + 8 * _LANES, _LFV + 9 * _LANES)
# the run's scalars: LW[l, 0, .] and LW[l, 1, .]
(_R_T, _R_H, _R_ST, _R_HGT, _R_HMIN, _R_SMIN, _R_AMAX, _R_NMAX, _R_TREC, _R_SAT, _R_HAT,
 _R_SAFT, _R_STEPS, _R_IT, _R_S0, _R_SD0, _R_NY) = range(17)
(_R_NTO, _R_CALLS, _R_TEND, _R_ASTOP, _R_STOP, _R_DECIDE, _R_SG0, _R_ON, _R_CELL,
 _R_CHAIN_LO, _R_CHAIN_HI, _R_VMAX, _R_VMAX_ALL) = range(13)
# the search's: LW[l, 2, .] and LW[l, 3, .]
(_Q_PC, _Q_JL, _Q_JH, _Q_W, _Q_N, _Q_J, _Q_KK, _Q_M, _Q_DS, _Q_REACH, _Q_FAULT, _Q_CALLS,
 _Q_OV, _Q_ON, _Q_EARLY, _Q_WFAULT, _Q_GUESS) = range(17)
_Q_NEED0, _Q_NEED1, _Q_D, _Q_J0, _Q_SG0 = range(5)
# the search's states (where a run's result goes, or what comes next): those of
# the stall-limit search (_lane_limit), then those that judge the steps (_lane_judge)
(_P_START, _P_FULL, _P_SEED0, _P_UP_LOOP, _P_UP, _P_DOWN_LOOP, _P_DOWN, _P_BISECT, _P_BIS,
 _P_LIMIT, _P_GRID_LOOP, _P_GRID, _P_CLASSES, _P_BEYOND_LOOP, _P_BEYOND, _P_BEYOND_END,
 _P_EARLY, _P_EARLY_RUN, _P_FINISH) = range(19)
# the kinds of run a state asks for: none; to T or the stall; below the stall
# limit (stopped once the verdicts are known); beyond the stall (the what-if)
_RUN_NONE, _RUN_FULL, _RUN_GRID, _RUN_BEYOND = range(4)


#: The model the per-model functions below are compiled for (True: speed free):
#: not a value of this module (None here) but a constant of each of their two
#: compilations (_model_variant), so that numba prunes the other model's branches
#: before it types them and each model's lane search compiles only its own
#: right-hand sides.
_MODEL_FREE = None
#: The lane search's functions written once for both models: name -> (the
#: Python function, numba's options).
_PER_MODEL = {}


def _per_model(**options):
    """Register a function of the lane search that reads the model from
    _MODEL_FREE; it is compiled once per model (_model_variant)."""
    def register(f):
        _PER_MODEL[f.__name__] = (f, options)
        return f
    return register


@_per_model()
def _lane_start(l, i, d, T, alpha_stop, stop_at_rec, decide, sg0, X9, U0, V, P, F, LW):
    """Start lane l's run of cell i at step d (integrate's beginning); False
    if it ended at once (its summary is then in LW[l, 9])."""
    free = _MODEL_FREE
    L = _LANES
    R0, R1 = LW[l, 0], LW[l, 1]
    u = LW[l, 10]
    u[0] = U0[i, 0] + d
    u[1], u[2] = U0[i, 1], U0[i, 2]
    y0 = X9[i]
    for j in range(3):
        F[(_LU + j) * L + l] = u[j]
    for j in range(9):
        F[_LY + j * L + l] = y0[j]
    fin = True
    if free:
        kf = _rhs_f(y0, u, P[i])
        for j in range(10):
            F[_LK + j * L + l if j < 9 else _FV_K + l] = kf[j]
            fin = fin and math.isfinite(kf[j])
        F[_FV_Y + l] = y0[9]
        of = _outputs_f(y0, u, P[i])
        s0, sd0, n0 = of[0], of[1], of[2]
        R1[_R_VMAX], R1[_R_VMAX_ALL] = y0[9], y0[9]
    else:
        k0 = _rhs(y0, u, V[i], P[i])
        for j in range(9):
            F[_LK + j * L + l] = k0[j]
            fin = fin and math.isfinite(k0[j])
        o = _outputs(y0, u, V[i], P[i])
        s0, sd0, n0 = o[0], o[1], o[2]
        R1[_R_VMAX], R1[_R_VMAX_ALL] = V[i], V[i]
    R1[_R_TEND], R1[_R_ASTOP] = T, alpha_stop
    R1[_R_STOP] = 1.0 if stop_at_rec else 0.0
    R1[_R_DECIDE] = 1.0 if decide else 0.0
    R1[_R_SG0] = sg0
    R1[_R_CALLS] = 1
    R1[_R_NTO] = n0
    R0[_R_NY] = n0
    R0[_R_T] = 0.0
    R0[_R_H] = 0.01
    st = RUNNING
    R0[_R_HGT] = 0.0
    R0[_R_HMIN] = 0.0
    R0[_R_SMIN] = s0
    R0[_R_AMAX] = y0[0]
    R0[_R_NMAX] = n0
    R0[_R_TREC] = math.nan
    R0[_R_SAT] = math.nan
    R0[_R_HAT] = math.nan
    R0[_R_SAFT] = math.nan
    R0[_R_STEPS] = 0
    R0[_R_IT] = 0
    R0[_R_S0], R0[_R_SD0] = s0, sd0
    if s0 > _SIGN_TOL and sd0 > _SIGN_TOL:
        R0[_R_TREC], R0[_R_SAT], R0[_R_HAT], R0[_R_SAFT] = 0.0, s0, 0.0, s0
        if stop_at_rec:
            st = DECIDED
    if not fin:
        st = FAILED
    R0[_R_ST] = st
    if st != RUNNING:
        _lane_end(l, F, LW)
        return False
    return True


@_jit()
def _lane_end(l, F, LW):
    """The summary of lane l's run into LW[l, 9] (integrate's end)."""
    L = _LANES
    R0, R1 = LW[l, 0], LW[l, 1]
    res = LW[l, 9]
    st = R0[_R_ST]
    if st == RUNNING:
        st = FAILED
    s_at, h_at = R0[_R_SAT], R0[_R_HAT]
    if math.isnan(R0[_R_TREC]):
        s_at = R0[_R_SMIN]
        h_at = R0[_R_HMIN]
    e0, e1 = F[_LY + 5 * L + l], F[_LY + 6 * L + l]
    e2, e3 = F[_LY + 7 * L + l], F[_LY + 8 * L + l]
    res[RES_STATUS] = st
    res[RES_T_END] = R0[_R_T]
    res[RES_T_STAR] = R0[_R_TREC]
    res[RES_SIN_GAMMA_MIN] = s_at
    res[RES_HEIGHT_AT_T_STAR] = h_at
    res[RES_HEIGHT_MIN] = R0[_R_HMIN]
    res[RES_ALPHA_MAX] = R0[_R_AMAX]
    res[RES_N_MAX] = R0[_R_NMAX]
    res[RES_SIN_GAMMA_AFTER] = R0[_R_SAFT]
    res[RES_SIN_GAMMA_END] = R0[_R_S0]
    res[RES_PHI_END] = math.atan2(2 * (e2 * e3 + e0 * e1), e0**2 - e1**2 - e2**2 + e3**2)
    res[RES_STEPS] = R0[_R_STEPS]
    res[RES_CALLS] = R1[_R_CALLS]
    res[RES_V_MAX_TO_T_STAR] = R1[_R_VMAX]
    res[RES_N_MAX_TO_T_STAR] = R1[_R_NTO]
    res[RES_V_MAX] = R1[_R_VMAX_ALL]
    res[RES_T_LEVEL] = math.nan


@_per_model(inline="always")
def _lane_step_end(l, V, F, LW):
    """The end of lane l's step (integrate's loop after the stages: error
    norm, step control, events, commit); True if its run ended."""
    free = _MODEL_FREE
    # (LW indexed in full, not through views such as LW[l, 0]: numba counts
    # the references of a view, atomically, on every step)
    L = _LANES
    hi = F[_LH + l]
    finite = True
    for j in range(9):
        if not math.isfinite(F[_LK + (54 + j) * L + l]):
            finite = False
    if free and not math.isfinite(F[_FV_K + 6 * L + l]):
        finite = False
    en = F[_LN + l]  # (the error norm and its power, every lane at once: the driver)
    finite = finite and math.isfinite(en)
    ok = finite and en <= 1.0
    if finite:
        fac = min(max(0.9 * F[_LN + 4 + l], 0.2), 5.0)
    else:
        fac = 0.2
    if not ok:
        fac = min(fac, 1.0)
    LW[l, 0, _R_H] = hi * fac
    if not ok:
        if hi * fac < 1e-9:
            LW[l, 0, _R_ST] = FAILED
            return True
        return LW[l, 0, _R_IT] >= 20000
    # accepted
    s0, sd0 = LW[l, 0, _R_S0], LW[l, 0, _R_SD0]
    s1 = F[(_LOUT + 9) * L + l]
    sd1 = F[(_LOUT + 10) * L + l]
    n1 = F[(_LOUT + 11) * L + l]
    t = LW[l, 0, _R_T]
    hgt = LW[l, 0, _R_HGT]
    if free:  # h' = V sin(gamma) with V varying: Hermite on V s and (V s)'
        v0, v1 = F[_FV_Y + l], F[_FV_X + l]
        f0, f1 = v0 * s0, v1 * s1
        g0 = F[_FV_K + l] * s0 + v0 * sd0
        g1 = F[_FV_K + 6 * L + l] * s1 + v1 * sd1
        dh = 0.5 * hi * (f0 + f1) + hi * hi / 12 * (g0 - g1)
    else:
        dh = V * (0.5 * hi * (s0 + s1) + hi * hi / 12 * (sd0 - sd1))
    h1 = hgt + dh
    a0, a1 = F[_LY + l], F[_LX * L + l]
    f0, f1 = F[_LK + l], F[_LK + 54 * L + l]
    t_rec = LW[l, 0, _R_TREC]
    had = not math.isnan(t_rec)
    am, sm, frac = _events(a0, a1, f0, f1, s0, s1, sd0, sd1, hi, had)
    fr = 1.0
    if had:
        LW[l, 0, _R_SAFT] = min(LW[l, 0, _R_SAFT], sm)
    elif not math.isinf(frac):
        fr = min(max(frac, 0.0), 1.0)
        LW[l, 0, _R_TREC] = t + fr * hi
        LW[l, 0, _R_SAT] = min(LW[l, 0, _R_SMIN], s0 + fr * (s1 - s0))
        LW[l, 0, _R_HAT] = min(LW[l, 0, _R_HMIN], hgt + fr * dh)
        LW[l, 0, _R_SAFT] = s1
    if free:
        v0, v1 = F[_FV_Y + l], F[_FV_X + l]
        LW[l, 1, _R_VMAX_ALL] = max(LW[l, 1, _R_VMAX_ALL], v1)
        if not had:
            LW[l, 1, _R_VMAX] = max(LW[l, 1, _R_VMAX], v0 + fr * (v1 - v0))
    if not had:
        n_y = LW[l, 0, _R_NY]
        LW[l, 1, _R_NTO] = max(LW[l, 1, _R_NTO], n_y + fr * (n1 - n_y))
    # commit
    fin = True
    for j in range(9):
        F[_LY + j * L + l] = F[(_LX + j) * L + l]
        F[_LK + j * L + l] = F[_LK + (54 + j) * L + l]
        fin = fin and math.isfinite(F[(_LX + j) * L + l])
    if free:
        F[_FV_Y + l] = F[_FV_X + l]
        F[_FV_K + l] = F[_FV_K + 6 * L + l]
        fin = fin and math.isfinite(F[_FV_X + l])
    t = t + hi
    LW[l, 0, _R_T] = t
    LW[l, 0, _R_S0], LW[l, 0, _R_SD0] = s1, sd1
    LW[l, 0, _R_NY] = n1
    LW[l, 0, _R_HGT] = h1
    LW[l, 0, _R_HMIN] = min(LW[l, 0, _R_HMIN], h1)
    if not had:
        LW[l, 0, _R_SMIN] = min(LW[l, 0, _R_SMIN], sm)
    LW[l, 0, _R_AMAX] = max(LW[l, 0, _R_AMAX], am)
    LW[l, 0, _R_NMAX] = max(LW[l, 0, _R_NMAX], n1)
    LW[l, 0, _R_STEPS] += 1
    st = RUNNING
    if t >= LW[l, 1, _R_TEND] * (1 - 1e-12):
        st = COMPLETED
    t_rec = LW[l, 0, _R_TREC]
    if LW[l, 1, _R_STOP] > 0 and not math.isnan(t_rec):
        st = DECIDED
    if LW[l, 1, _R_DECIDE] > 0 and not math.isnan(t_rec) and LW[l, 0, _R_SAFT] < LW[l, 1, _R_SG0]:
        st = DECIDED
    if am >= LW[l, 1, _R_ASTOP]:
        st = STALLED
    if not fin:
        st = FAILED
    LW[l, 0, _R_ST] = st
    return st != RUNNING or LW[l, 0, _R_IT] >= 20000


@_jit()
def _lane_probe_end(l, LW):
    """A stall-limit run of lane l has ended: True if it did not stall (its
    summary then kept as the latest safe run)."""
    return _probe_end(LW[l, 9], LW[l, 11], LW[l, 15])


@_jit()
def _lane_judged(Q, res, g0, phi_level, v_ne, n_lim):
    """A run of the admissible grid or beyond the stall has ended (summary
    `res`): its calls counted and the limits it exceeded noted in the
    search's scalars Q; returns its verdicts (Eq. 21, sustained)."""
    Q[_Q_CALLS] += res[RES_CALLS]
    eq, sus, ov, on = _verdicts(res, g0, phi_level, v_ne, n_lim)
    if ov:
        Q[_Q_OV] = 1.0
    if on:
        Q[_Q_ON] = 1.0
    return eq, sus


@_jit()
def _lane_reset(Q, Q3, flags, best, cls, limit, g0, dTi, want_sus):
    """A cell's search begins: nothing found yet. Returns the travel step's
    run (its kind, state), or no run where the trim is at the travel."""
    flags[0], flags[1] = 0.0, 0.0
    for c in range(2):
        for j in range(VERDICT_WIDTH):
            best[c, j] = math.nan
        cls[c] = -1
        limit[c] = math.nan
    Q[_Q_OV], Q[_Q_ON], Q[_Q_EARLY], Q[_Q_FAULT] = 0.0, 0.0, 0.0, 0.0
    Q[_Q_CALLS], Q[_Q_DS], Q[_Q_REACH] = 0.0, math.nan, 0.0
    Q3[_Q_SG0] = math.sin(g0 - _SIGN_TOL)  # (a run below it has failed the sustained bound)
    if not want_sus:
        cls[1] = NOT_RECOVERED  # not asked: runs may stop at t*
    if not dTi < 0:
        cls[0] = NOT_RECOVERED
        cls[1] = NOT_RECOVERED
        Q[_Q_DS] = 0.0
        return _RUN_NONE, _P_EARLY
    return _RUN_FULL, _P_FULL


@_jit()
def _lane_limit(pc, l, LW, dTi, step_tol):
    """The stall-limit search's state `pc` of lane l: the full travel, then
    the stall limit on the grid dT j / N (N = 2^k, the grid of a bisection of
    [0, dT] to step_tol), the largest safe j, j = 0 safe and j = N not. From a
    guess (the neighbouring cell's limit), a search that widens 1, 2, 4, ...
    steps from it brackets the limit, then halving; without one, plain halving
    of [0, N]. Both end on the same j wherever safety is monotone in the pull.
    Returns (the kind of run to start, its step, the next state)."""
    Q, Q3 = LW[l, 2], LW[l, 3]
    if pc == _P_FULL:
        if _lane_probe_end(l, LW):
            Q[_Q_DS] = dTi
            return _RUN_NONE, 0.0, _P_LIMIT
        Q[_Q_REACH] = 1.0
        N = 1
        while abs(dTi) / N > step_tol:
            N *= 2
        Q[_Q_N], Q[_Q_JL], Q[_Q_JH] = N, 0, N
        guess = Q[_Q_GUESS]
        if guess < 0 and guess > dTi and N > 2:
            j0 = min(max(int(round(guess / dTi * N)), 1), N - 1)
            Q3[_Q_J0] = j0
            return _RUN_FULL, dTi * (j0 / N), _P_SEED0
        return _RUN_NONE, 0.0, _P_BISECT
    if pc == _P_SEED0:
        if _lane_probe_end(l, LW):
            Q[_Q_JL], Q[_Q_W] = Q3[_Q_J0], 1
            return _RUN_NONE, 0.0, _P_UP_LOOP
        Q[_Q_JH], Q[_Q_W] = Q3[_Q_J0], 1
        return _RUN_NONE, 0.0, _P_DOWN_LOOP
    if pc == _P_UP_LOOP:
        if Q[_Q_JL] + Q[_Q_W] < Q[_Q_JH]:
            j = Q[_Q_JL] + Q[_Q_W]
            Q[_Q_J] = j
            return _RUN_FULL, dTi * (j / Q[_Q_N]), _P_UP
        return _RUN_NONE, 0.0, _P_BISECT
    if pc == _P_UP:
        if _lane_probe_end(l, LW):
            Q[_Q_JL], Q[_Q_W] = Q[_Q_J], 2 * Q[_Q_W]
            return _RUN_NONE, 0.0, _P_UP_LOOP
        Q[_Q_JH] = Q[_Q_J]
        return _RUN_NONE, 0.0, _P_BISECT
    if pc == _P_DOWN_LOOP:
        if Q[_Q_JH] - Q[_Q_W] > Q[_Q_JL]:
            j = Q[_Q_JH] - Q[_Q_W]
            Q[_Q_J] = j
            return _RUN_FULL, dTi * (j / Q[_Q_N]), _P_DOWN
        return _RUN_NONE, 0.0, _P_BISECT
    if pc == _P_DOWN:
        if _lane_probe_end(l, LW):
            Q[_Q_JL] = Q[_Q_J]
            return _RUN_NONE, 0.0, _P_BISECT
        Q[_Q_JH], Q[_Q_W] = Q[_Q_J], 2 * Q[_Q_W]
        return _RUN_NONE, 0.0, _P_DOWN_LOOP
    if pc == _P_BISECT:
        jl, jh = int(Q[_Q_JL]), int(Q[_Q_JH])
        if jh - jl > 1:
            j = (jl + jh) // 2
            Q[_Q_J] = j
            return _RUN_FULL, dTi * (j / Q[_Q_N]), _P_BIS
        Q[_Q_DS] = dTi * (jl / Q[_Q_N])
        return _RUN_NONE, 0.0, _P_LIMIT
    # _P_BIS
    if _lane_probe_end(l, LW):
        Q[_Q_JL] = Q[_Q_J]
    else:
        Q[_Q_JH] = Q[_Q_J]
    return _RUN_NONE, 0.0, _P_BISECT


@_jit()
def _lane_classes(Q, cls, best):
    """The classes known once the admissible steps are judged (-1: the
    beyond-stall what-if decides)."""
    for c in range(2):
        if cls[c] >= 0:
            continue
        if not math.isnan(best[c, V_STEP]):
            cls[c] = RECOVERED
        elif Q[_Q_OV] > 0:
            cls[c] = OVERSPEED
        elif Q[_Q_ON] > 0:
            cls[c] = OVERSTRESS
        elif Q[_Q_FAULT] > 0:
            cls[c] = NUMERICAL_FAULT
        elif Q[_Q_REACH] == 0:
            cls[c] = NOT_RECOVERED


@_jit()
def _lane_judge(pc, l, LW, dTi, g0, step_spacing, phi_level, want_sus, v_ne, n_lim):
    """The search's state `pc` of lane l once the stall limit is known: the
    stall-limit step judged on its run of the search (the latest safe one),
    the admissible grid ds k / m, the largest pull first (the first that
    meets a criterion is its best among the grid; runs stop once both
    verdicts are known), the classes, the beyond-stall what-if, and the whole
    run of a reported Eq. (21) step that stopped early. Returns (the kind of
    run to start, its step, the next state)."""
    Q, Q3 = LW[l, 2], LW[l, 3]
    res, flags = LW[l, 9], LW[l, 11]
    best, cls, limit = LW[l, 12:14], LW[l, 14, :2], LW[l, 14, 2:4]
    if pc == _P_LIMIT:
        Q[_Q_CALLS] += flags[1]
        Q[_Q_FAULT] = 1.0 if flags[0] > 0 else 0.0
        ds = Q[_Q_DS]
        if not ds < 0:
            return _RUN_NONE, 0.0, _P_CLASSES
        safe = LW[l, 15]
        eq, sus, ov, on = _verdicts(safe, g0, phi_level, v_ne, n_lim)
        Q[_Q_OV], Q[_Q_ON] = 1.0 if ov else 0.0, 1.0 if on else 0.0
        if eq:
            _take(best, 0, ds, safe)
        if sus:
            _take(best, 1, ds, safe)
        m = _n_between(ds, step_spacing)
        Q[_Q_M], Q[_Q_KK] = m, m - 1
        return _RUN_NONE, 0.0, _P_GRID_LOOP
    if pc == _P_GRID_LOOP:
        kk = Q[_Q_KK]
        if kk >= 1:
            d = Q[_Q_DS] * kk / Q[_Q_M]
            need0 = math.isnan(best[0, V_STEP]) or d < best[0, V_STEP]
            need1 = want_sus and (math.isnan(best[1, V_STEP]) or d < best[1, V_STEP])
            if need0 or need1:
                Q3[_Q_NEED0], Q3[_Q_NEED1], Q3[_Q_D] = need0, need1, d
                return _RUN_GRID, d, _P_GRID
        return _RUN_NONE, 0.0, _P_CLASSES
    if pc == _P_GRID:
        eq, sus = _lane_judged(Q, res, g0, phi_level, v_ne, n_lim)
        if eq and Q3[_Q_NEED0] > 0:
            _take(best, 0, Q3[_Q_D], res)
            Q[_Q_EARLY] = 1.0 if res[RES_STATUS] == DECIDED else 0.0
        if sus and Q3[_Q_NEED1] > 0:
            _take(best, 1, Q3[_Q_D], res)
        if math.isnan(res[RES_T_STAR]) and res[RES_STATUS] == FAILED:
            Q[_Q_FAULT] = 1.0
        Q[_Q_KK] -= 1
        return _RUN_NONE, 0.0, _P_GRID_LOOP
    if pc == _P_CLASSES:
        _lane_classes(Q, cls, best)
        if cls[0] < 0 or cls[1] < 0:
            Q[_Q_M] = _n_between(dTi - Q[_Q_DS], step_spacing)
            Q[_Q_KK], Q[_Q_WFAULT] = 1, 0.0
            return _RUN_NONE, 0.0, _P_BEYOND_LOOP
        return _RUN_NONE, 0.0, _P_EARLY
    if pc == _P_BEYOND_LOOP:
        kk = Q[_Q_KK]
        if kk <= Q[_Q_M]:
            ds = Q[_Q_DS]
            d = ds + (dTi - ds) * kk / Q[_Q_M]
            Q3[_Q_D] = d
            return _RUN_BEYOND, d, _P_BEYOND
        return _RUN_NONE, 0.0, _P_BEYOND_END
    if pc == _P_BEYOND:
        eq, sus = _lane_judged(Q, res, g0, phi_level, v_ne, n_lim)
        if cls[0] < 0 and eq and math.isnan(limit[0]):
            limit[0] = Q3[_Q_D]
        if cls[1] < 0 and sus and math.isnan(limit[1]):
            limit[1] = Q3[_Q_D]
        if math.isnan(res[RES_T_STAR]) and res[RES_STATUS] == FAILED:
            Q[_Q_WFAULT] = 1.0
        if ((cls[0] >= 0 or not math.isnan(limit[0]))
                and (cls[1] >= 0 or not math.isnan(limit[1]))):
            return _RUN_NONE, 0.0, _P_BEYOND_END
        Q[_Q_KK] += 1
        return _RUN_NONE, 0.0, _P_BEYOND_LOOP
    if pc == _P_BEYOND_END:
        for c in range(2):
            if cls[c] < 0:
                if not math.isnan(limit[c]):
                    cls[c] = STALL_LIMITED
                elif Q[_Q_WFAULT] > 0:
                    cls[c] = NUMERICAL_FAULT
                else:
                    cls[c] = NOT_RECOVERED
        if Q[_Q_WFAULT] > 0:
            Q[_Q_FAULT] = 1.0
        return _RUN_NONE, 0.0, _P_EARLY
    if pc == _P_EARLY:
        if cls[0] == RECOVERED and Q[_Q_EARLY] > 0:
            return _RUN_FULL, best[0, V_STEP], _P_EARLY_RUN
        return _RUN_NONE, 0.0, _P_FINISH
    # _P_EARLY_RUN: the whole run of the reported step, its height lost and peaks over [0, T]
    Q[_Q_CALLS] += res[RES_CALLS]
    best[0, V_HEIGHT_TOTAL] = max(0.0, -res[RES_HEIGHT_MIN])
    best[0, V_ALPHA_MAX] = res[RES_ALPHA_MAX]
    best[0, V_N_MAX] = res[RES_N_MAX]
    best[0, V_V_MAX] = res[RES_V_MAX]
    return _RUN_NONE, 0.0, _P_FINISH


@_jit()
def _lane_write(o, LW, l, want_sus):
    """Lane l's cell found: its row `o` of the output (kernel.classify_chunk's)."""
    Q = LW[l, 2]
    best, cls, limit = LW[l, 12:14], LW[l, 14, :2], LW[l, 14, 2:4]
    o[OUT_CLASS_EQ21] = cls[0]
    o[OUT_CLASS_SUSTAINED] = cls[1] if want_sus else -1
    o[OUT_STALL_STEP] = Q[_Q_DS]
    o[OUT_FAULT] = Q[_Q_FAULT]
    o[OUT_CALLS] = Q[_Q_CALLS]
    for c in range(2):
        b = OUT_VERDICT + VERDICT_WIDTH * c
        for j in range(VERDICT_WIDTH):
            o[b + j] = best[c, j] if cls[c] == RECOVERED else math.nan
        if cls[c] == STALL_LIMITED:
            o[b] = limit[c]


@_per_model()
def _lane_search(l, X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol, step_spacing,
                 phi_level, want_sus, v_ne, n_lim, out, F, LW):
    """The search of lane l's cell as a state machine: from the state in
    LW[l, 2, _Q_PC] (the start, or the step whose run has just ended), on to
    the next run (started: True) or the end of the cell (its row of `out`
    written: False)."""
    Q = LW[l, 2]
    i = int(LW[l, 1, _R_CELL])
    dTi = dT[i]
    g0 = gamma0[i]
    stop_t = not want_sus
    pc = int(Q[_Q_PC])
    while True:
        d = 0.0
        if pc == _P_START:
            kind, pc = _lane_reset(Q, LW[l, 3], LW[l, 11], LW[l, 12:14], LW[l, 14, :2],
                                   LW[l, 14, 2:4], g0, dTi, want_sus)
            d = dTi
        elif pc <= _P_BIS:
            kind, d, pc = _lane_limit(pc, l, LW, dTi, step_tol)
        elif pc == _P_FINISH:
            _lane_write(out[i], LW, l, want_sus)
            return False
        else:
            kind, d, pc = _lane_judge(pc, l, LW, dTi, g0, step_spacing, phi_level, want_sus,
                                      v_ne, n_lim)
        if kind != _RUN_NONE:
            Q[_Q_PC] = pc
            if _lane_start(l, i, d, T, a_none if kind == _RUN_BEYOND else a_s,
                           stop_t and kind != _RUN_FULL, want_sus and kind != _RUN_FULL,
                           LW[l, 3, _Q_SG0] if kind != _RUN_FULL else 0.0, X9, U0, V, P, F,
                           LW):
                return True
            # (the run ended at once: its summary is in res; on to its state)


@_per_model()
def _lane_next(l, nxt, chains, X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol,
               step_spacing, phi_level, want_sus, v_ne, n_lim, seed, out, F, LW):
    """Give lane l its next cell (of its chain, else of the next chain to be
    handed out: nxt[0], which the lanes of every thread take from) and start
    its search, until a run is under way (the lane on) or no cell is left
    (the lane off)."""
    free = _MODEL_FREE
    L = _LANES
    R1 = LW[l, 1]
    while True:
        i = int(R1[_R_CELL]) + 1
        if R1[_R_ON] == 0 or i >= R1[_R_CHAIN_HI]:
            c = int(_take_chain(nxt.ctypes.data, 0))
            if c >= chains.shape[0]:
                R1[_R_ON] = 0.0
                return
            i = int(chains[c, 0])
            R1[_R_CHAIN_LO], R1[_R_CHAIN_HI] = chains[c, 0], chains[c, 1]
        R1[_R_CELL] = i
        R1[_R_ON] = 1.0
        LW[l, 2, _Q_GUESS] = (out[i - 1, 2] if seed[i] > 0 and i > R1[_R_CHAIN_LO]
                              else math.nan)
        if not free:  # (the lane form reads them from Z; the speed-free model from P)
            F[_LV * L + l] = V[i]
            for j in range(P.shape[1]):
                F[(_LP + j) * L + l] = P[i, j]
        LW[l, 2, _Q_PC] = _P_START
        if _lane_search(l, X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol,
                        step_spacing, phi_level, want_sus, v_ne, n_lim, out, F, LW):
            return


@_per_model(inline="always")
def _lane_stage_args(F, stage):
    """The stage's argument of every lane (the 9 states of every lane in one
    loop; the speed-free model's V after them)."""
    free = _MODEL_FREE
    if stage == 1:
        for i in range(_N36):
            F[_ZX + i] = F[_LY + i] + F[_LH + i] * _A21 * F[_LK + i]
    elif stage == 2:
        for i in range(_N36):
            F[_ZX + i] = F[_LY + i] + F[_LH + i] * (_A31 * F[_LK + i]
                                              + _A32 * F[_LK + _N36 + i])
    elif stage == 3:
        for i in range(_N36):
            F[_ZX + i] = F[_LY + i] + F[_LH + i] * (_A41 * F[_LK + i]
                                              + _A42 * F[_LK + _N36 + i]
                                              + _A43 * F[_LK + 2 * _N36 + i])
    elif stage == 4:
        for i in range(_N36):
            F[_ZX + i] = F[_LY + i] + F[_LH + i] * (_A51 * F[_LK + i]
                                              + _A52 * F[_LK + _N36 + i]
                                              + _A53 * F[_LK + 2 * _N36 + i]
                                              + _A54 * F[_LK + 3 * _N36 + i])
    elif stage == 5:
        for i in range(_N36):
            F[_ZX + i] = F[_LY + i] + F[_LH + i] * (_A61 * F[_LK + i]
                                              + _A62 * F[_LK + _N36 + i]
                                              + _A63 * F[_LK + 2 * _N36 + i]
                                              + _A64 * F[_LK + 3 * _N36 + i]
                                              + _A65 * F[_LK + 4 * _N36 + i])
    else:
        for i in range(_N36):
            F[_ZX + i] = F[_LY + i] + F[_LH + i] * (_A71 * F[_LK + i]
                                              + _A73 * F[_LK + 2 * _N36 + i]
                                              + _A74 * F[_LK + 3 * _N36 + i]
                                              + _A75 * F[_LK + 4 * _N36 + i]
                                              + _A76 * F[_LK + 5 * _N36 + i])
    if free:
        L = _LANES
        for l in range(L):
            h = F[_LH + l]
            y = F[_FV_Y + l]
            k0, k1, k2 = F[_FV_K + l], F[_FV_K + L + l], F[_FV_K + 2 * L + l]
            k3, k4, k5 = F[_FV_K + 3 * L + l], F[_FV_K + 4 * L + l], F[_FV_K + 5 * L + l]
            if stage == 1:
                x = y + h * _A21 * k0
            elif stage == 2:
                x = y + h * (_A31 * k0 + _A32 * k1)
            elif stage == 3:
                x = y + h * (_A41 * k0 + _A42 * k1 + _A43 * k2)
            elif stage == 4:
                x = y + h * (_A51 * k0 + _A52 * k1 + _A53 * k2 + _A54 * k3)
            elif stage == 5:
                x = y + h * (_A61 * k0 + _A62 * k1 + _A63 * k2 + _A64 * k3 + _A65 * k4)
            else:
                x = y + h * (_A71 * k0 + _A73 * k2 + _A74 * k3 + _A75 * k4 + _A76 * k5)
            F[_FV_X + l] = x


@_jit()
def _free_lanes_rhs(F, LW, P, stage):
    """The speed-free model's right-hand side at every lane's stage argument, lane
    by lane (rhs_q; at the last stage rhs_outputs_q): its derivatives to the
    stage's rows (at the last stage the outputs to the lane form's output
    rows, as rhs_outputs_lanes)."""
    L = _LANES
    for l in range(L):
        if LW[l, 1, _R_ON] <= 0:
            continue
        i = int(LW[l, 1, _R_CELL])
        x = LW[l, 4]
        for j in range(9):
            x[j] = F[_ZX + j * L + l]
        x[9] = F[_FV_X + l]
        if stage == 6:
            g = _rhs_out_f(x, LW[l, 10], P[i])
            for j in range(9):
                F[_LK + (9 * stage + j) * L + l] = g[j]
            F[_FV_K + 6 * L + l] = g[9]
            for j in range(3):
                F[(_LOUT + 9 + j) * L + l] = g[10 + j]
        else:
            f = _rhs_f(x, LW[l, 10], P[i])
            for j in range(9):
                F[_LK + (9 * stage + j) * L + l] = f[j]
            F[_FV_K + stage * L + l] = f[9]


@_per_model(inline="always")
def _lane_rhs(F, LW, P, stage):
    """The right-hand side of every lane at the stage's argument: the lane
    forms' derivatives (their sines and cosines filled first) written to the
    stage's rows, a form per stage (the last, rhs_outputs_lanes, with the
    outputs to the output rows); the speed-free model's lane by lane,
    likewise."""
    free = _MODEL_FREE
    if free:
        _free_lanes_rhs(F, LW, P, stage)
    elif stage == 1:
        _rhs_k1(F)
    elif stage == 2:
        _rhs_k2(F)
    elif stage == 3:
        _rhs_k3(F)
    elif stage == 4:
        _rhs_k4(F)
    elif stage == 5:
        _rhs_k5(F)
    else:
        _rhs_out_lanes(F)


@_per_model(inline="always")
def _lane_norms(F, rtol, atol):
    """The error norms of every lane's step, and its step factor."""
    free = _MODEL_FREE
    L = _LANES
    for i in range(_N36):  # the terms of the error norm, every lane at once
        e = F[_LH + i] * (_E1 * F[_LK + i] + _E3 * F[_LK + 2 * _N36 + i]
                          + _E4 * F[_LK + 3 * _N36 + i] + _E5 * F[_LK + 4 * _N36 + i]
                          + _E6 * F[_LK + 5 * _N36 + i] + _E7 * F[_LK + 6 * _N36 + i])
        sc = atol + rtol * max(abs(F[_LY + i]), abs(F[_ZX + i]))
        F[_LE + i] = e / sc
    if free:
        for l in range(L):
            e = F[_LH + l] * (_E1 * F[_FV_K + l] + _E3 * F[_FV_K + 2 * L + l]
                              + _E4 * F[_FV_K + 3 * L + l] + _E5 * F[_FV_K + 4 * L + l]
                              + _E6 * F[_FV_K + 5 * L + l] + _E7 * F[_FV_K + 6 * L + l])
            sc = atol + rtol * max(abs(F[_FV_Y + l]), abs(F[_FV_X + l]))
            F[_FV_E + l] = e / sc
    for l in range(L):  # the error norms (the sum as integrate's: in its order,
        F[_LN + l] = 0.0  # each square fused with its addition)
    for j in range(9):
        for l in range(L):
            F[_LN + l] += F[_LE + j * L + l] ** 2
    if free:
        for l in range(L):
            F[_LN + l] += F[_FV_E + l] ** 2
            F[_LN + l] = math.sqrt(F[_LN + l] / 10)
    else:
        for l in range(L):
            F[_LN + l] = math.sqrt(F[_LN + l] / 9)
    _step_factors(F)


@_per_model(inline="always")
def _lane_loop(X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol, step_spacing, rtol, atol,
               phi_level, want_sus, v_ne, n_lim, seed, out, chains, nxt, F, LW):
    """The cells of `chains` (rows [lo, hi), each a seeding chain) with
    _LANES lanes in lockstep. ``nxt``: the next chain to
    hand out (one value, 0 at the start, taken atomically: the threads that
    search the same chains share it). ``F``: the lanes' flat array (of the
    length kernel.lane_layout()[5]), ``LW``: their scalars (LANE_WORK); the
    thread's own. X9: states of 9 values, or of 10 (V last) speed free."""
    L = _LANES
    free = _MODEL_FREE
    for j in range(F.shape[0]):
        F[j] = 0.0
    for l in range(L):
        F[_LN + 8 + l] = -0.2  # (the exponent of the step factor)
    for l in range(L):
        LW[l, 1, _R_ON] = 0.0
        LW[l, 1, _R_CELL] = -1.0
    for l in range(L):
        _lane_next(l, nxt, chains, X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol,
                   step_spacing, phi_level, want_sus, v_ne, n_lim, seed, out, F, LW)
    c = _cycles() if _PARTS else 0
    while True:
        on = False
        for l in range(L):
            if LW[l, 1, _R_ON] > 0:
                LW[l, 0, _R_IT] += 1
                F[_LH + l] = min(min(LW[l, 0, _R_H], 0.5), T - LW[l, 0, _R_T])
                on = True
            else:
                F[_LH + l] = 0.0
        if not on:
            break
        for j in range(1, 9):
            for l in range(L):
                F[_LH + j * L + l] = F[_LH + l]
        if _PARTS:
            c = _part(F, 0, c)
        for stage in range(1, 7):
            _lane_stage_args(F, stage)
            if _PARTS:
                c = _part(F, 1, c)
            if not free:
                _trig_lanes(F)
            if _PARTS:
                c = _part(F, 2, c)
            _lane_rhs(F, LW, P, stage)
            if _PARTS:
                c = _part(F, 3, c)
        _lane_norms(F, rtol, atol)
        if _PARTS:
            c = _part(F, 4, c)
        for l in range(L):
            if LW[l, 1, _R_ON] > 0:
                LW[l, 1, _R_CALLS] += 6
                i = int(LW[l, 1, _R_CELL])
                ended = _lane_step_end(l, V[i], F, LW)
                if _PARTS:
                    c = _part(F, 5, c)
                if ended:
                    _lane_end(l, F, LW)
                    if not _lane_search(l, X9, U0, V, P, gamma0, T, a_s, a_none, dT,
                                        step_tol, step_spacing, phi_level, want_sus, v_ne,
                                        n_lim, out, F, LW):
                        _lane_next(l, nxt, chains, X9, U0, V, P, gamma0, T, a_s, a_none,
                                   dT, step_tol, step_spacing, phi_level, want_sus, v_ne,
                                   n_lim, seed, out, F, LW)
                    if _PARTS:
                        c = _part(F, 6, c)


def _model_variant(free):
    """The per-model functions (_per_model) compiled for one model (`free`):
    each a copy of its Python function whose globals are this module's with
    _MODEL_FREE = `free` and the other per-model names bound to their copies
    of the same model. Returns those globals."""
    import types

    g = dict(globals())
    g["_MODEL_FREE"] = free
    for name, (f, options) in _PER_MODEL.items():
        copy = types.FunctionType(f.__code__, g, name, f.__defaults__, f.__closure__)
        # (a name of its own: numba names a function's machine code by its
        # qualified name and a count of the process that compiled it, and two
        # entries compiled in two processes, loaded into a third, would
        # otherwise share one another's callees)
        copy.__qualname__ = f"{name}_{'free' if free else 'constant'}"
        g[name] = _jit(**options)(copy)
    return g


_lane_loop_constant = _model_variant(False)["_lane_loop"]
_lane_loop_free = _model_variant(True)["_lane_loop"]


@_entry_jit(nogil=True)
def _classify_lanes(X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol, step_spacing,
                    rtol, atol, phi_level, want_sus, v_ne, n_lim, seed, out, chains, nxt, F,
                    LW):
    """The lane search of the constant-speed model (without the GIL; see
    _lane_loop): its machine code holds only that model's right-hand sides."""
    _lane_loop_constant(X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol, step_spacing,
                        rtol, atol, phi_level, want_sus, v_ne, n_lim, seed, out, chains, nxt,
                        F, LW)


@_entry_jit(nogil=True)
def _classify_lanes_free(X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol, step_spacing,
                         rtol, atol, phi_level, want_sus, v_ne, n_lim, seed, out, chains, nxt,
                         F, LW):
    """The lane search of the speed-free model (states of 10 values, V last;
    without the GIL; see _lane_loop)."""
    _lane_loop_free(X9, U0, V, P, gamma0, T, a_s, a_none, dT, step_tol, step_spacing, rtol,
                    atol, phi_level, want_sus, v_ne, n_lim, seed, out, chains, nxt, F, LW)



#: The one signature of each compiled entry (see :func:`compile_kernel`).
_A1, _A2 = "float64[::1]", "float64[:, ::1]"
_INTEGRATE_SIG = (f"void({_A1}, {_A1}, float64, {_A1}, float64, float64, boolean, float64, "
                  f"float64, float64, float64, int64, {_A1}, boolean, float64, {_A1}, float64, "
                  f"{_A2})")
FLY_SIG = (f"void({_A2}, {_A1}, {_A2}, {_A2}, float64, float64, float64, float64, float64, "
           f"float64, {_A2}, int64, int64, {_A2})")
_A3 = "float64[:, :, ::1]"
LANES_SIG = (f"void({_A2}, {_A2}, {_A1}, {_A2}, {_A1}, float64, float64, float64, {_A1}, "
             f"float64, float64, float64, float64, float64, boolean, float64, float64, "
             f"{_A1}, {_A2}, {_A2}, {_A1}, {_A1}, {_A3})")
TRIM_SIG = (f"void({_A2}, {_A1}, {_A1}, {_A1}, {_A2}, float64, int64, {_A1}, int64, int64, "
            f"{_A2})")
#: The entries, their one signature, the uncached functions they call that must
#: be compiled first with their own one signature, and about how long the first
#: compilation of each takes on one core of an idle machine [s] (measured on a
#: 2-core one: 2.4, 11.6, 8.3 and 7.2 s, integrate 6.5 s; a slower 2-core
#: machine took about twice as long). (integrate: not an entry of its own, but
#: the kernel's tests call it directly.)
_ENTRIES = {
    "integrate": (integrate, _INTEGRATE_SIG, (), 7),
    "_fly_range": (_fly_range, FLY_SIG, ("integrate",), 8),
    "_trim_range": (_trim_range, TRIM_SIG, (), 3),
    "_classify_lanes": (_classify_lanes, LANES_SIG, (), 12),
    "_classify_lanes_free": (_classify_lanes_free, LANES_SIG, (), 9),
}
_ENTRY_LOCK = threading.RLock()
#: Seconds a load from numba's cache may take before the compilation is announced.
NOTICE_AFTER = 2.0


def entry(name):
    """Kernel entry `name`, compiled (or loaded from numba's cache) on its
    first use in the process (:func:`compile_entries`)."""
    f = _ENTRIES[name][0]
    if not f.signatures:
        compile_entries([name])
    return f


#: numba keys its cache files on the path of the source file too: an installation
#: elsewhere (another virtual environment) has its own entries in the same folder.
_WHERE = __import__("hashlib").sha256(os.path.abspath(__file__).encode()).hexdigest()[:12]


def _marker(name):
    """The file that says entry `name` of this installation is in numba's cache
    (None: no cache)."""
    if not CACHE_FOLDER:
        return None
    return os.path.join(CACHE_FOLDER, f"spiralctl-cached-{name}-{_WHERE}")


def _compile(name):
    """Compile (or load from numba's cache) entry `name` with its one
    signature. Its uncached callees, which the entry loaded from the cache
    does not need, are compiled first with theirs, unless the entry's marker
    says it is in the cache; the marker is written once it is."""
    f, sig, deps = _ENTRIES[name][:3]
    marker = _marker(name)
    if marker is None or not os.path.exists(marker):
        for d in deps:
            g, dsig = _ENTRIES[d][:2]
            if not g.signatures:
                g.compile(dsig)
                g.disable_compile()
    f.compile(sig)
    f.disable_compile()
    if marker is not None:
        with contextlib.suppress(OSError):
            open(marker, "a").close()


def _compilers(todo):
    """On a first compilation of entries of `todo` (a cache folder, no marker,
    and no other process compiling it already: this one then waits for that
    one's lock): the processes that compile them into the cache, each entry
    in a process of its own (numba compiles on one core; the entries share no
    compiled code); [] otherwise. This process then loads every entry from the cache,
    so that a first run runs the same machine code as every later one (code
    numba runs as it compiles it can differ from the same code loaded from
    its cache in the last bits of a few results)."""
    import subprocess
    import sys

    if CACHE_FOLDER is None:
        return []
    procs = []
    for n in (n for n in todo if not os.path.exists(_marker(n))
              and not compiling_elsewhere(CACHE_FOLDER, n)):
        code = f"from spiralctl.maps import _kernel_jit as k; k.compile_entries([{n!r}], here=True)"
        try:
            procs.append(subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.DEVNULL,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        except OSError:  # (no process to be had: this one compiles them)
            break
    return procs


def _seconds(todo):
    """About how long the first compilation of the entries `todo` takes on
    this machine's cores (each entry on one core; the longest, or their sum
    shared by the cores)."""
    secs = [_ENTRIES[n][3] for n in todo]
    return max(max(secs), -(-sum(secs) // max(1, min(len(secs), cores()))))


def compile_entries(names, here=False):
    """Compile (or load from numba's cache) the entries `names`, each under
    its compile lock.

    Each entry gets its one signature, and no other: the literal constants
    of the integrator's call sites (``False``, ``20000``) would otherwise each
    compile a variant. On a first compilation the entries are compiled by
    processes of their own (:func:`_compilers`; `here`: in this one) and
    then loaded from the cache. A compilation that outlasts a load from the
    cache (NOTICE_AFTER) is announced by one line on standard error."""
    with _ENTRY_LOCK:
        todo = [n for n in dict.fromkeys(names) if not _ENTRIES[n][0].signatures]
        if not todo:
            return
        secs = _seconds(todo)
        where = (f"kept in {CACHE_FOLDER}" if CACHE_FOLDER
                 else "not cached: compiled again in each process")
        said = []

        def say(text):
            if not said:
                said.append(text)
                _cache_dir.note(text)

        timer = threading.Timer(NOTICE_AFTER, say, (
            f"compiling the map kernel once, about {secs} s ({where})",))
        timer.daemon = True
        timer.start()
        try:
            for proc in ([] if here else _compilers(todo)):
                proc.wait()  # (one that failed leaves its entries to this process)
            for n in todo:
                f = _ENTRIES[n][0]
                with compile_lock(CACHE_FOLDER, n, on_wait=partial(
                        say, "waiting for another process that compiles the map kernel")):
                    if not f.signatures:
                        _compile(n)
        finally:
            timer.cancel()


def compile_kernel():
    """Compile (or load from numba's cache) every entry of the kernel."""
    for name in _ENTRIES:
        entry(name)
