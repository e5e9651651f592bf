"""Benchmark: the model's right-hand side over several trajectories at once (SIMD lanes).

The map kernel (:mod:`spiralctl.kernel`) flies one trajectory at a time, so
its arithmetic is scalar, and the arithmetic bound of ``bench_map.py``
counts the vector units. This measures, in one run, what the generated
right-hand side (``spiralctl/_generated_scalar.py``, ``rhs_q``) costs per
trajectory and call in three forms, each compiled by numba with the
kernel's options and called in the same loop:

1. ``scalar``: the generated function, one trajectory per call (as the kernel);
2. ``lanes-2d``: the same expressions over L trajectories, one row per state
   of 2-D arrays (the inputs and the outputs in two arrays; the sines and
   cosines of the lanes taken first, in a loop of their own);
3. ``lanes-flat``: the same, every lane's inputs and outputs in one flat
   array indexed ``row * LANES + lane`` with ``LANES`` a compile-time
   constant; and the same again with the sines and cosines replaced by
   polynomials (what the arithmetic alone costs).

For each it prints the time per trajectory and call and whether the
compiled loop is vectorised (packed divisions and fused multiply-adds in
its machine code). The lane forms are written here from the generated
scalar function's text; nothing of them is used by the package.

Run: ``python benchmarks/bench_lanes.py [--calls 4000000]``
"""

import argparse
import inspect
import re
import time

import numpy as np
from numba import njit

from spiralctl import _generated_scalar as gs
from spiralctl._kernel_jit import JIT_OPTIONS
from spiralctl.aircraft import default_aircraft
from spiralctl.models import get_model

#: Rows of the lanes' input: the 9 states, the 3 controls, sin/cos of alpha and beta.
_SC = {"sin(alpha)": 12, "cos(alpha)": 13, "sin(beta)": 14, "cos(beta)": 15}
_N_IN, _N_OUT = 16, 9


def _parts():
    """(parameter lines, state lines, body lines, returned expressions) of rhs_q."""
    lines = inspect.getsource(gs.rhs_q).splitlines()[2:]
    params, states, body, rets, in_ret = [], [], [], [], False
    for ln in (s.strip() for s in lines):
        if not ln:
            continue
        if ln == "return (":
            in_ret = True
        elif ln == ")":
            in_ret = False
        elif in_ret:
            rets.append(ln.rstrip(","))
        elif re.fullmatch(r"\w+ = P\[\d+\]", ln):
            params.append(ln)
        elif re.fullmatch(r"\w+ = [xu]\[\d+\]", ln):
            states.append(ln)
        else:
            body.append(ln)
    assert len(rets) == _N_OUT and len(states) == 12, "rhs_q is not of the expected form"
    return params, states, body, rets


def _lane_source(flat: bool, lanes: int, polynomials: bool = False) -> str:
    """Source of rhs_lanes(IN, V, P, K) (2-D) or rhs_lanes(Z, V, P) (flat)."""
    params, states, body, rets = _parts()

    def at(row):
        return f"Z[{row} * LANES + l]" if flat else f"IN[{row}, l]"

    def out(row):
        return f"Z[{_N_IN + row} * LANES + l]" if flat else f"K[{row}, l]"

    def sc(text):
        for k, row in _SC.items():
            text = text.replace(k, at(row))
        assert "sin(" not in text and "cos(" not in text, text
        return text

    head = "def rhs_lanes(Z, V, P):" if flat else "def rhs_lanes(IN, V, P, K):"
    n = "LANES" if flat else "IN.shape[1]"
    src = ["from math import sin, cos", f"LANES = {lanes}", head, f"    for l in range({n}):"]
    for k, row in _SC.items():
        arg = at(0 if "alpha" in k else 1)
        if polynomials:  # (not the functions: what the arithmetic alone costs)
            fn = f"({arg} * (1.0 - {arg} * {arg} / 6.0))" if k.startswith("sin") else \
                f"(1.0 - {arg} * {arg} / 2.0)"
        else:
            fn = f"{k[:3]}({arg})"
        src.append(f"        {at(row)} = {fn}")
    src += ["    " + p for p in params]
    src.append(f"    for l in range({n}):")
    for st in states:  # alpha = x[0] -> alpha = IN[0, l]; delta_e = u[0] -> row 9
        name, rhs = st.split(" = ")
        row = int(rhs[2:-1]) + (9 if rhs[0] == "u" else 0)
        src.append(f"        {name} = {at(row)}")
    src += ["        " + sc(b) for b in body]
    src += [f"        {out(j)} = {sc(r)}" for j, r in enumerate(rets)]
    return "\n".join(src) + "\n"


def _compile(src: str):
    ns = {}
    exec(compile(src, "<rhs_lanes>", "exec"), ns)  # (source written above from the package's)
    return njit(**JIT_OPTIONS)(ns["rhs_lanes"])


def _packed(fn) -> str:
    asm = next(iter(fn.inspect_asm().values()))
    n_div = asm.count("vdivpd")
    n_fma = len(re.findall(r"vfn?m(?:add|sub)\w*pd", asm))
    return f"vectorised ({n_div} vdivpd, {n_fma} packed FMA)" if n_div or n_fma else \
        "not vectorised (no packed division or FMA)"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=4_000_000,
                    help="trajectory-calls timed per form")
    a = ap.parse_args()
    P = np.ascontiguousarray(np.asarray(get_model().params(default_aircraft()), float))
    x0 = np.array([0.1, 0.01, 0.05, 0.02, 0.1, 0.9, 0.1, 0.1, 0.3])
    u0 = np.array([-0.05, 0.0, 0.0])
    opts = JIT_OPTIONS

    rhs = njit(**opts)(gs.rhs_q)

    @njit(**opts)
    def loop_scalar(X, U, V, P, K, n):
        for _ in range(n):
            for l in range(X.shape[1]):
                g = rhs(X[:, l], U[:, l], V, P)
                for j in range(9):
                    K[j, l] = g[j]
            for j in range(9):
                for l in range(X.shape[1]):
                    X[j, l] += 1e-12 * K[j, l]
        return X[0, 0]

    results = []
    L = 8
    X = np.ascontiguousarray(np.repeat(x0[:, None], L, 1))
    X[0] += np.linspace(0, 0.01, L)
    U = np.ascontiguousarray(np.repeat(u0[:, None], L, 1))
    K = np.zeros((9, L))
    loop_scalar(X, U, 35.0, P, K, 2)
    n = a.calls // L
    t0 = time.perf_counter()
    loop_scalar(X, U, 35.0, P, K, n)
    t_scalar = (time.perf_counter() - t0) / (n * L)
    results.append(("scalar (one trajectory per call)", t_scalar, "-"))

    r2 = _compile(_lane_source(False, L))

    @njit(**opts)
    def loop_2d(IN, V, P, K, n):
        for _ in range(n):
            r2(IN, V, P, K)
            for j in range(9):
                for l in range(IN.shape[1]):
                    IN[j, l] += 1e-12 * K[j, l]
        return IN[0, 0]

    IN = np.zeros((_N_IN, L))
    IN[:9], IN[9:12] = X, U
    loop_2d(IN, 35.0, P, K, 2)
    t0 = time.perf_counter()
    loop_2d(IN, 35.0, P, K, n)
    results.append((f"lanes-2d, {L} lanes", (time.perf_counter() - t0) / (n * L), _packed(r2)))

    for lanes, poly in ((4, False), (8, False), (16, False), (8, True)):
        rf = _compile(_lane_source(True, lanes, poly))

        @njit(**opts)
        def loop_flat(Z, V, P, n):
            for _ in range(n):
                rf(Z, V, P)
                for j in range(9):
                    for l in range(lanes):
                        Z[j * lanes + l] += 1e-12 * Z[(_N_IN + j) * lanes + l]
            return Z[0]

        Z = np.zeros((_N_IN + _N_OUT) * lanes)
        Z[:_N_IN * lanes] = np.repeat(np.concatenate([x0, u0, np.zeros(4)]), lanes)
        Z[:lanes] += np.linspace(0, 0.01, lanes)
        loop_flat(Z, 35.0, P, 2)
        m = a.calls // lanes
        t0 = time.perf_counter()
        loop_flat(Z, 35.0, P, m)
        name = f"lanes-flat, {lanes} lanes" + (", sin/cos as polynomials" if poly else "")
        results.append((name, (time.perf_counter() - t0) / (m * lanes), _packed(rf)))

    print(f"the right-hand side of the constant-speed model, numba options {opts}, "
          f"{a.calls:,} trajectory-calls per form:")
    for name, t, how in results:
        print(f"  {name:<46s} {t * 1e9:6.1f} ns per trajectory and call "
              f"({t_scalar / t:4.2f}x the scalar); {how}")


if __name__ == "__main__":
    main()
