"""The one sympy model: Eqs. (1)-(8) of [1]_, their Jacobians, the trim equations.

Everything numeric in spiralctl comes from the expressions built here: the
nonlinear right-hand side, the exact Jacobians A = df/dx and B = df/du, the
flight-path angle (Eq. 8) and its gradient, and the gliding-turn trim
equations (Eqs. 9-10) with their Jacobian. The derivation takes a few
seconds, so it is not run by the package at all: :func:`generate` prints a
plain numpy module, committed as ``spiralctl/model/generated.py``, and a test
checks that regenerating it reproduces it byte for byte. Regenerate with::

    python -m spiralctl.model.symbolic            # rewrite spiralctl/model/generated.py
    python -m spiralctl.model.symbolic --check    # exit 1 if it is stale

The speed-free model (:class:`FreeModel`: the same dynamics with V a state,
the along-path force equation, drag and thrust) is generated the same way
into ``spiralctl/model/generated_free.py``.

Symbols
-------
States ``alpha, beta, p, q, r, phi, theta`` [rad, rad/s], inputs
``delta_e, delta_a, delta_r`` [rad], the speed ``V`` [m/s] and the parameters
of :data:`spiralctl.aircraft.aircraft_file.PARAM_NAMES` (SI); each aerodynamic derivative D
is the cubic polynomial ``D_0 + D_1 alpha + D_2 alpha**2 + D_3 alpha**3``.

References
----------
.. [1] Cross-Coupling Between Longitudinal and Lateral Aircraft Dynamics in a Spiral
   Dive, Sec. II, Eqs. (1)-(10), Appendix B (full reference: the model reference,
   section The paper).
"""

from __future__ import annotations

import re
import sys
from functools import lru_cache
from pathlib import Path

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from ..aircraft.aircraft_file import MAX_POLY_TERMS, PARAM_NAMES, PHYSICAL_NAMES

__all__ = [
    "STATE_NAMES",
    "QSTATE_NAMES",
    "INPUT_NAMES",
    "TRIM_UNKNOWNS",
    "Model",
    "build_model",
    "generate",
    "FREE_STATE_NAMES",
    "FREE_QSTATE_NAMES",
    "FREE_EXTRA_NAMES",
    "FREE_PARAM_NAMES",
    "FreeModel",
    "build_free_model",
    "body_axis_derivation",
    "generate_free",
    "generate_scalar_free",
]

STATE_NAMES = ("alpha", "beta", "p", "q", "r", "phi", "theta")
#: States of every nonlinear integration: the attitude as a quaternion.
QSTATE_NAMES = ("alpha", "beta", "p", "q", "r", "e0", "e1", "e2", "e3")
INPUT_NAMES = ("delta_e", "delta_a", "delta_r")
#: Unknowns of the gliding-turn trim (the model reference, section Trim).
TRIM_UNKNOWNS = ("alpha", "beta", "theta", "psi_dot", "delta_e", "delta_a", "delta_r")

GENERATED = Path(__file__).with_name("generated.py")
#: The scalar form for the compiled map kernel (:mod:`spiralctl.maps.kernel`).
GENERATED_SCALAR = Path(__file__).with_name("generated_scalar.py")


class Model:
    """The symbolic model: symbols and expressions (attributes below).

    The forces and moments are written once, in terms of the direction of
    gravity in body axes ``(gx, gy, gz)`` (unit vector, down). Two attitude
    forms close the equations:

    * Euler angles (phi, theta), as in [1]_: ``gx = -sin(theta)``,
      ``gy = sin(phi) cos(theta)``, ``gz = cos(phi) cos(theta)``, with the
      kinematics of Eqs. (6)-(7). This form is the paper's; the trim and the
      linear models of Sec. V use it.
    * A unit quaternion ``e0..e3`` (body to north-east-down), whose
      kinematics ``e' = Omega(p, q, r) e / 2`` have no singularity: every
      nonlinear integration uses it, so a pull that loops the aircraft
      through theta = +-90 deg is an ordinary trajectory. phi, theta and psi
      are then outputs. The gravity direction is divided by ``|e|**2`` so
      that a drift of the quaternion's norm cannot change the physics.

    Attributes
    ----------
    x, u : list of Symbol
        Euler states and inputs.
    xq : list of Symbol
        Quaternion states ``alpha, beta, p, q, r, e0, e1, e2, e3``.
    V : Symbol
        Speed [m/s].
    P : list of Symbol
        Parameters, in the order of ``PARAM_NAMES``.
    f : Matrix, shape (7, 1)
        Right-hand side of Eqs. (1)-(7) (Euler form).
    fq : Matrix, shape (9, 1)
        The same dynamics with quaternion kinematics.
    coeffs : dict of str to Expr
        C_L, C_m, C_y, C_l, C_n (with the alpha-dot terms resolved), Euler form.
    sin_gamma, sin_gamma_q : Expr
        Eq. (8) in either form.
    """

    def __init__(self):
        x = sp.symbols(STATE_NAMES, real=True)
        u = sp.symbols(INPUT_NAMES, real=True)
        xq = sp.symbols(QSTATE_NAMES, real=True)
        V = sp.Symbol("V", positive=True)
        P = sp.symbols(PARAM_NAMES, real=True)
        self.x, self.u, self.xq, self.V, self.P = list(x), list(u), list(xq), V, list(P)
        alpha, beta, p, q, r, phi, theta = x
        e0, e1, e2, e3 = xq[5:]
        gx, gy, gz = sp.symbols("g_x g_y g_z", real=True)
        self.par = par = dict(zip(PARAM_NAMES, P))

        def D(name):
            """Derivative `name` as a polynomial in alpha (Horner form)."""
            cs = [par[f"{name}_{k}"] for k in range(MAX_POLY_TERMS)]
            expr = cs[-1]
            for c in reversed(cs[:-1]):
                expr = c + alpha * expr
            return expr

        self.D = D
        dyn, coeffs, sin_gamma, load_factor = self._dynamics(x[:5], (gx, gy, gz), u, V, D)

        # Euler form, [1] Eqs. (1)-(8).
        euler = {gx: -sp.sin(theta), gy: sp.sin(phi) * sp.cos(theta),
                 gz: sp.cos(phi) * sp.cos(theta)}
        phi_dot = p + q * sp.tan(theta) * sp.sin(phi) + r * sp.tan(theta) * sp.cos(phi)  # Eq. (6)
        theta_dot = q * sp.cos(phi) - r * sp.sin(phi)  # [1] Eq. (7)
        self.f = sp.Matrix([d.xreplace(euler) for d in dyn] + [phi_dot, theta_dot])
        self.coeffs = {k: v.xreplace(euler) for k, v in coeffs.items()}
        self.sin_gamma = sin_gamma.xreplace(euler)
        self.load_factor = load_factor.xreplace(euler)

        # Quaternion form: gravity (down) in body axes is the third row of the
        # body-to-earth rotation, divided by |e|^2.
        n2 = e0**2 + e1**2 + e2**2 + e3**2
        quat = {gx: 2 * (e1 * e3 - e0 * e2) / n2, gy: 2 * (e2 * e3 + e0 * e1) / n2,
                gz: (e0**2 - e1**2 - e2**2 + e3**2) / n2}
        e_dot = [(-p * e1 - q * e2 - r * e3) / 2, (p * e0 + r * e2 - q * e3) / 2,
                 (q * e0 - r * e1 + p * e3) / 2, (r * e0 + q * e1 - p * e2) / 2]
        self.fq = sp.Matrix([d.xreplace(quat) for d in dyn] + e_dot)
        self.sin_gamma_q = sin_gamma.xreplace(quat)
        self.load_factor_q = load_factor.xreplace(quat)
        self.cy_q = coeffs["Cy"].xreplace(quat)

        # Heading and position (do not feed back; paper Fig. 2). Body velocity
        # (u, v, w) rotated to north-east-down by the 3-2-1 Euler angles.
        psi = sp.Symbol("psi", real=True)
        self.psi = psi
        self.psi_dot = (q * sp.sin(phi) + r * sp.cos(phi)) / sp.cos(theta)
        ub = V * sp.cos(alpha) * sp.cos(beta)
        vb = V * sp.sin(beta)
        wb = V * sp.sin(alpha) * sp.cos(beta)
        cph, sph, cth, sth, cps, sps = (sp.cos(phi), sp.sin(phi), sp.cos(theta),
                                        sp.sin(theta), sp.cos(psi), sp.sin(psi))
        self.north_dot = (cth * cps * ub + (sph * sth * cps - cph * sps) * vb
                          + (cph * sth * cps + sph * sps) * wb)
        self.east_dot = (cth * sps * ub + (sph * sth * sps + cph * cps) * vb
                         + (cph * sth * sps - sph * cps) * wb)
        self.h_dot = V * self.sin_gamma  # up-positive; -down_dot of the rotation
        # The same from the quaternion (rows 1-2 of the body-to-earth rotation).
        self.north_dot_q = ((e0**2 + e1**2 - e2**2 - e3**2) * ub + 2 * (e1 * e2 - e0 * e3) * vb
                            + 2 * (e1 * e3 + e0 * e2) * wb) / n2
        self.east_dot_q = (2 * (e1 * e2 + e0 * e3) * ub + (e0**2 - e1**2 + e2**2 - e3**2) * vb
                           + 2 * (e2 * e3 - e0 * e1) * wb) / n2
        self.h_dot_q = V * self.sin_gamma_q

        # Gliding-turn trim, [1] Eqs. (9)-(10) (model reference, trim).
        psid, phi0, gamma0 = sp.symbols("psi_dot phi0 gamma0", real=True)
        self.trim_z = [alpha, beta, theta, psid, u[0], u[1], u[2]]
        self.trim_args = (phi0, gamma0)
        kin = {p: -psid * sp.sin(theta), q: psid * sp.sin(phi0) * sp.cos(theta),
               r: psid * sp.cos(phi0) * sp.cos(theta), phi: phi0}
        res = [self.f[i].subs(kin) for i in range(5)]  # [1] Eq. (9), Eqs. (1)-(5)
        res.append(self.coeffs["Cy"].subs(kin))  # [1] Eq. (10), coordinated turn
        res.append(self.sin_gamma.subs(kin) - sp.sin(gamma0))  # [1] Eq. (8) gives gamma0
        self.trim_residual = sp.Matrix(res)

    def _dynamics(self, x5, gvec, u, V, D):
        """Eqs. (1)-(5) of [1]_ with gravity direction `gvec` in body axes.

        Returns the five derivatives, the coefficients, sin(gamma) (Eq. 8) and
        the load factor, as expressions in ``gvec``.
        """
        alpha, beta, p, q, r = x5
        gx, gy, gz = gvec
        de, da, dr = u
        par = self.par
        m, Ix, Iy, Iz, S, b, cbar, rho, g, Ixz = (par[n] for n in PHYSICAL_NAMES)
        qbar = rho * V**2 / 2
        k = qbar * S / (m * V)
        qh, ph, rh = q * cbar / (2 * V), p * b / (2 * V), r * b / (2 * V)

        # Lift without its alpha-dot term (Appendix B definitions).
        CL_static = D("CL0") + D("CLa") * alpha + D("CLq") * qh + D("CLde") * de
        # [1] Eq. (1); with CLadot != 0 alpha' stands on both sides:
        # alpha' = N - k CLadot (alpha' cbar/2V) / cos(beta)  => solve for alpha'.
        # (g sin(theta) = -g gx, g cos(theta) cos(phi) = g gz.)
        N = q + ((-g / V * gx - r * sp.sin(beta)) * sp.sin(alpha)
                 + (g / V * gz - p * sp.sin(beta)) * sp.cos(alpha)
                 - k * CL_static) / sp.cos(beta)
        alpha_dot = N / (1 + k * D("CLadot") * cbar / (2 * V) / sp.cos(beta))
        adh = alpha_dot * cbar / (2 * V)
        CL = CL_static + D("CLadot") * adh
        Cm = D("Cm0") + D("Cma") * alpha + D("Cmq") * qh + D("Cmde") * de + D("Cmadot") * adh
        # Constant terms Cy0, Cl0, Cn0 (polynomials in alpha) hold an asymmetric
        # aircraft's side force and moments at zero sideslip, rates and surfaces.
        Cy = (D("Cy0") + D("Cyb") * beta + D("Cyp") * ph + D("Cyr") * rh
              + D("Cydr") * dr)
        Cl = (D("Cl0") + D("Clb") * beta + D("Clp") * ph + D("Clr") * rh + D("Clda") * da
              + D("Cldr") * dr)
        Cn = (D("Cn0") + D("Cnb") * beta + D("Cnp") * ph + D("Cnr") * rh + D("Cnda") * da
              + D("Cndr") * dr)

        beta_dot = (p * sp.sin(alpha) - r * sp.cos(alpha)
                    + (k * Cy + g / V * gy) / sp.cos(beta))  # [1] Eq. (2)
        # [1] Eqs. (3)-(5), with the product of inertia Ixz of a body with a
        # plane of symmetry (x-z):  Ix p' - Ixz r' = L1,  Iz r' - Ixz p' = N1.
        L1 = qbar * S * b * Cl + (Iy - Iz) * q * r + Ixz * p * q
        N1 = qbar * S * b * Cn + (Ix - Iy) * p * q - Ixz * q * r
        det = Ix * Iz - Ixz**2
        p_dot = (Iz * L1 + Ixz * N1) / det  # [1] Eq. (3)
        q_dot = ((Iz - Ix) * p * r + Ixz * (r**2 - p**2)
                 + qbar * S * cbar * Cm) / Iy  # [1] Eq. (4)
        r_dot = (Ixz * L1 + Ix * N1) / det  # [1] Eq. (5)
        # [1] Eq. (8): elevation of the velocity vector, -(velocity . gravity) / V.
        sin_gamma = (-gx * sp.cos(beta) * sp.cos(alpha) - gy * sp.sin(beta)
                     - gz * sp.cos(beta) * sp.sin(alpha))
        load_factor = qbar * S * CL / (m * g)
        coeffs = {"CL": CL, "Cm": Cm, "Cy": Cy, "Cl": Cl, "Cn": Cn}
        return [alpha_dot, beta_dot, p_dot, q_dot, r_dot], coeffs, sin_gamma, load_factor


@lru_cache(maxsize=1)
def build_model() -> Model:
    """The symbolic model (built once per process, a few seconds)."""
    return Model()


# -- code generation -------------------------------------------------------

_HEADER = '''"""GENERATED by spiralctl/model/symbolic.py from the sympy model. Do not edit.

Regenerate with ``python -m spiralctl.model.symbolic``; tests/model/test_symbolic.py
checks that this file is what the model gives. Every function is plain numpy
and broadcasts: each state, input, V or parameter may be a scalar or an
array (all of one shape), and the result is a tuple of such arrays.
"""
# fmt: off
# flake8: noqa
from numpy import sin, cos, tan, arcsin, sqrt

'''


class _NumpyPrinter(PythonCodePrinter):
    """The printer of the numpy modules: ``sign(x)`` (the derivative of ``|x|``) as the
    speed-free module's ``corner_sign`` (broadcasting; 0 at x = 0 as sympy's, and
    within :data:`BETA_CORNER` of it), not the scalar conditional of PythonCodePrinter."""

    def _print_sign(self, e):
        return f"corner_sign({self._print(e.args[0])})"


#: |beta| [rad] within which the speed-free Jacobians take d|beta|/dbeta = 0, as at
#: beta = 0: the trim of a symmetric aircraft has beta = 0 only to round-off (1e-16 ..
#: 1e-14 rad measured), and a sign taken from round-off would give the linear model
#: one side's slope of the corner instead of their mean; any sideslip a real trim has
#: is orders of magnitude larger (0.02 deg = 3.5e-4 rad is the smallest measured).
BETA_CORNER = 1e-9


def _function(name, args, exprs, doc):
    """Source of one numpy function computing `exprs` (a list) with cse."""
    replacements, reduced = sp.cse(list(exprs), symbols=sp.numbered_symbols("_c"),
                                   optimizations="basic")
    printer = _NumpyPrinter(
        {"fully_qualified_modules": False, "standard": "python3"})

    def pr(e):
        s = printer.doprint(e)
        return (s.replace("math.", "").replace("asin(", "arcsin("))

    lines = [f"def {name}({', '.join(a for a, _ in args)}):", f'    """{doc}"""']
    for a, names in args:
        if names:
            lines.append(f"    {', '.join(names)}, = {a}")
    for s, e in replacements:
        lines.append(f"    {s} = {pr(e)}")
    lines.append("    return (")
    for e in reduced:
        lines.append(f"        {pr(e)},")
    lines.append("    )")
    return "\n".join(lines) + "\n"


_SCALAR_HEADER = '''"""GENERATED by spiralctl/model/symbolic.py from the sympy model. Do not edit.

The scalar form of the quaternion model, for the compiled map kernel
(spiralctl/maps/kernel.py compiles these functions with numba): each argument is
a 1-D array indexed element by element, each function returns a tuple of
floats. Regenerate with ``python -m spiralctl.model.symbolic``;
tests/model/test_symbolic.py checks that this file is what the model gives.
"""
# fmt: off
# flake8: noqa
from math import sin, cos, tan, asin, sqrt

'''


def _scalar_parts(args, exprs):
    """The pieces of a scalar function of `exprs` with cse: the inputs it reads
    (name, array, index), the cse lines (name, text) and the returned texts
    (computed once per model: the lane forms print the same functions again)."""
    return _scalar_parts_of(tuple((a, tuple(n) if n else None) for a, n in args),
                            tuple(exprs))


@lru_cache(maxsize=16)
def _scalar_parts_of(args, exprs):
    replacements, reduced = sp.cse(list(exprs), symbols=sp.numbered_symbols("_c"),
                                   optimizations="basic")
    printer = PythonCodePrinter(
        {"fully_qualified_modules": False, "standard": "python3"})

    def pr(e):
        return printer.doprint(e).replace("math.", "")

    used = set().union(*(e.free_symbols for e in list(exprs)))
    loads = [(nm, a, i) for a, names in args for i, nm in enumerate(names or ())
             if sp.Symbol(nm, real=True) in used or sp.Symbol(nm, positive=True) in used]
    # (a constant as a float: the tuple is then of one type, indexable)
    rets = [repr(float(e)) if e.is_number else pr(e) for e in reduced]
    return loads, [(str(s_), pr(e)) for s_, e in replacements], rets


def _scalar_function(name, args, exprs, doc):
    """Source of one scalar function computing `exprs` with cse; array args indexed."""
    loads, body, rets = _scalar_parts(args, exprs)
    lines = [f"def {name}({', '.join(a for a, _ in args)}):", f'    """{doc}"""']
    lines += [f"    {nm} = {a}[{i}]" for nm, a, i in loads]
    lines += [f"    {s_} = {e}" for s_, e in body]
    lines += ["    return ("] + [f"        {r}," for r in rets] + ["    )"]
    return "\n".join(lines) + "\n"


#: Lanes of the lane form (:func:`_lanes_function`): AVX2's four float64.
LANES = 4
#: A sine, cosine or tangent of one input in the printed scalar code.
_TRIG_CALL = re.compile(r"\b(sin|cos|tan)\((\w+)\)")


def _trig_calls(body, rets) -> set:
    """The sine, cosine and tangent calls ("sin(alpha)", ...) in the printed
    cse lines `body` and returned texts `rets` of :func:`_scalar_parts`."""
    return {m_.group(0) for t in [e for _, e in body] + rets for m_ in _TRIG_CALL.finditer(t)}


def _lanes_layout(M) -> dict:
    """Rows of the lane form's flat array Z (row r of lane l at Z[r * LANES + l]):
    the state, the controls, V, the parameters, the sines and cosines, then
    the outputs (the 9 derivatives and sin(gamma), its rate, the load factor)."""
    rows, r = {}, 0
    for nm in [str(s) for s in M.xq] + [str(s) for s in M.u] + ["V"] + [str(s) for s in M.P]:
        rows[nm] = r
        r += 1
    return rows


def _lanes_function(name, args, exprs, doc, rows, trig, out_row):
    """Source of `exprs` over LANES trajectories at once, for a vectorising
    compiler: the arithmetic of :func:`_scalar_function` (the same cse, the
    same text, so the same rounding), every input and output a row of the flat
    array Z. The sines and cosines are read from the rows `trig`
    ({"sin(alpha)": row, ...}), which the caller fills first (``trig_lanes``,
    or a vector library: a call to the C library's sine stops a loop from
    being vectorised). `out_row`: the row of the first output, the others
    after it; or a row for each output."""
    loads, body, rets = _scalar_parts(args, exprs)
    out = [out_row + j for j in range(len(rets))] if isinstance(out_row, int) else out_row
    fn = _TRIG_CALL

    def sub(text):
        out = fn.sub(lambda m_: "_" + m_.group(1) + "_" + m_.group(2), text)
        if re.search(r"\b(sin|cos|tan|asin)\(", out):
            raise ValueError(f"{name}: a function of more than one input in {text}")
        return out

    at = {nm: f"Z[{rows[nm] * LANES} + l]" for nm in rows}
    seen = _trig_calls(body, rets)
    lines = [f"def {name}(Z):", f'    """{doc}"""', "    for l in range(LANES):"]
    lines += [f"        {nm} = {at[nm]}" for nm, _, _ in loads]
    lines += [f"        _{f_}_{arg} = Z[{trig[f'{f_}({arg})'] * LANES} + l]"
              for f_, arg in sorted(fn.fullmatch(c).groups() for c in seen)]
    lines += [f"        {s_} = {sub(e)}" for s_, e in body]
    lines += [f"        Z[{out[j] * LANES} + l] = {sub(r)}" for j, r in enumerate(rets)]
    return "\n".join(lines) + "\n"


def _lanes_module(M, XQ, U, Pp, fq, outs) -> str:
    """The lane forms of rhs_q and rhs_outputs_q, the sines and cosines they
    read, and the layout of Z."""
    rows = _lanes_layout(M)
    n_in = len(rows)
    args = [XQ, U, ("V", ["V"]), Pp]
    _, body, rets = _scalar_parts(args, fq + outs)
    calls = sorted(_trig_calls(body, rets))
    trig = {c: n_in + k for k, c in enumerate(calls)}
    out_row = n_in + len(trig)
    lane_rows = out_row + len(fq) + len(outs)
    lane_k = lane_rows + len(fq)  # (after the lane rows, the state at the step's start)
    arg_of = {c: _TRIG_CALL.fullmatch(c).group(2) for c in calls}
    pairs = {f_: tuple((rows[arg_of[c]], trig[c]) for c in calls if c.startswith(f_ + "("))
             for f_ in ("sin", "cos", "tan")}
    if pairs["tan"]:  # pragma: no cover - the model has none
        raise ValueError("the lane form has no tangent")
    trig_fn = ["def trig_lanes(Z):",
               '    """The rows of the sines and cosines that the lane forms read (the C '
               'library\'s)."""',
               "    for l in range(LANES):"]
    trig_fn += [f"        Z[{trig[c] * LANES} + l] = {c[:3]}(Z[{rows[arg_of[c]] * LANES} + l])"
                for c in calls]
    parts = [
        "#: The lane form: lanes, and the rows of Z (row r of lane l at Z[r * LANES + l]).\n",
        f"LANES = {LANES}\n",
        f"LANE_X, LANE_U, LANE_V, LANE_P = {rows[XQ[1][0]]}, {rows[U[1][0]]}, {rows['V']}, "
        f"{rows[Pp[1][0]]}\n",
        f"LANE_OUT = {out_row}\n",
        f"LANE_ROWS = {lane_rows}\n",
        "#: The first row of the integrator's stage derivatives, after the lane form's\n"
        "#: rows and the state at the step's start (spiralctl.maps.kernel.lane_layout):\n"
        "#: rhs_lanes_k<s> (rhs_outputs_lanes: s = 6) writes stage s's derivatives\n"
        "#: to rows LANE_K + 9 s...\n",
        f"LANE_K = {lane_k}\n",
        "#: (input row, output row) of each sine and cosine that the lane forms read.\n",
        f"LANE_SIN = {pairs['sin']!r}\n",
        f"LANE_COS = {pairs['cos']!r}\n\n\n",
        "\n".join(trig_fn) + "\n",
        "\n\n",
        _lanes_function("rhs_lanes", args, fq,
                        "rhs_q over the LANES trajectories of Z (the derivatives to rows "
                        "LANE_OUT...), its sines and cosines filled first.", rows, trig,
                        out_row),
        "\n\n",
        _lanes_function("rhs_outputs_lanes", args, fq + outs,
                        "rhs_outputs_q over the LANES trajectories of Z: the derivatives "
                        "to rows LANE_K + 54... (the integrator's last stage, 6), the outputs "
                        "to rows LANE_OUT + 9..., its sines and cosines filled first.", rows,
                        trig, [lane_k + 54 + j for j in range(len(fq))]
                        + [out_row + len(fq) + j for j in range(len(outs))]),
    ]
    # rhs_lanes again for each of the Dormand-Prince stages 1-5 of the integrator
    # (stage 6 is rhs_outputs_lanes's, with the outputs), its derivatives written
    # to that stage's rows, so that no stage needs a copy (each offset a
    # constant: with a run-time offset LLVM does not vectorise the lanes)
    for st in range(1, 6):
        parts += ["\n\n", _lanes_function(
            f"rhs_lanes_k{st}", args, fq, f"rhs_lanes with the derivatives to rows LANE_K + "
            f"{9 * st}... (the integrator's stage {st}).", rows, trig, lane_k + 9 * st)]
    return "".join(parts)


def _trim_functions(write, M, Vv, Pp) -> list:
    """The trim residual and its Jacobian as `write` (:func:`_function` or
    :func:`_scalar_function`) writes them, with a blank line between."""
    args = [("z", [str(s) for s in M.trim_z]), ("phi0", None), ("gamma0", None), Vv, Pp]
    return [write("trim_residual", args, list(M.trim_residual),
                  "Eqs. (9)-(10) and Eq. (8) = gamma0 in the trim unknowns."),
            "\n\n",
            write("trim_jacobian", args, list(M.trim_residual.jacobian(M.trim_z)),
                  "Jacobian of trim_residual, row-major, 49 entries.")]


def generate_scalar() -> str:
    """Source text of ``spiralctl/model/generated_scalar.py`` (deterministic)."""
    M = build_model()
    XQ = ("x", [str(s) for s in M.xq])
    U = ("u", [str(s) for s in M.u])
    Vv = ("V", None)
    Pp = ("P", [str(s) for s in M.P])
    sgq_dot = (sp.Matrix([M.sin_gamma_q]).jacobian(M.xq) * M.fq)[0]
    parts = [
        f"N_PARAMS = {len(M.P)}\n\n\n",
        _scalar_function("rhs_q", [XQ, U, Vv, Pp], list(M.fq),
                         "The 9 derivatives with quaternion attitude."),
        "\n\n",
        _scalar_function("outputs_q", [XQ, U, Vv, Pp],
                         [M.sin_gamma_q, sgq_dot, M.load_factor_q],
                         "sin(gamma) (Eq. 8), its rate, load factor L/W."),
        "\n\n",
        _scalar_function("rhs_outputs_q", [XQ, U, Vv, Pp],
                         list(M.fq) + [M.sin_gamma_q, sgq_dot, M.load_factor_q],
                         "rhs_q and outputs_q together (12 values: one evaluation shares "
                         "their common terms)."),
        "\n\n",
        _scalar_function("ned_q", [XQ, Vv], [M.north_dot_q, M.east_dot_q, M.h_dot_q],
                         "north_dot, east_dot, h_dot (height up)."),
        "\n\n",
        *_trim_functions(_scalar_function, M, Vv, Pp),
        "\n\n",
        _lanes_module(M, XQ, U, Pp, list(M.fq),
                      [M.sin_gamma_q, sgq_dot, M.load_factor_q]),
    ]
    return _SCALAR_HEADER.replace("quaternion model,", "quaternion model and of the trim\n"
                                  "equations,") + "".join(parts)


def generate() -> str:
    """Source text of ``spiralctl/model/generated.py`` (deterministic)."""
    M = build_model()
    X = ("x", [str(s) for s in M.x])
    U = ("u", [str(s) for s in M.u])
    Vv = ("V", None)
    Pp = ("P", [str(s) for s in M.P])
    A = M.f.jacobian(M.x)
    B = M.f.jacobian(M.u)
    gamma = sp.asin(M.sin_gamma)
    grad_sg = sp.Matrix([M.sin_gamma]).jacobian(M.x)
    sg_dot = (grad_sg * M.f)[0]
    cos_gamma = sp.sqrt(1 - M.sin_gamma**2)
    Z = ("z", [str(s) for s in M.trim_z])
    XQ = ("x", [str(s) for s in M.xq])
    sgq_dot = (sp.Matrix([M.sin_gamma_q]).jacobian(M.xq) * M.fq)[0]
    parts = [
        f"STATE_NAMES = {tuple(str(s) for s in M.x)!r}\n",
        f"QSTATE_NAMES = {tuple(str(s) for s in M.xq)!r}\n",
        f"INPUT_NAMES = {tuple(str(s) for s in M.u)!r}\n",
        f"PARAM_NAMES = {tuple(str(s) for s in M.P)!r}\n",
        f"TRIM_UNKNOWNS = {tuple(str(s) for s in M.trim_z)!r}\n\n\n",
        _function("rhs", [X, U, Vv, Pp], list(M.f),
                  "Eqs. (1)-(7): the 7 state derivatives."),
        "\n\n",
        _function("jac_x", [X, U, Vv, Pp], list(A),
                  "A = df/dx, row-major, 49 entries."),
        "\n\n",
        _function("jac_u", [X, U, Vv, Pp], list(B),
                  "B = df/du, row-major, 21 entries."),
        "\n\n",
        _function("outputs", [X, U, Vv, Pp],
                  [gamma, sg_dot / cos_gamma, M.load_factor, M.coeffs["Cy"]],
                  "gamma (Eq. 8), gamma_dot, load factor L/W, C_y."),
        "\n\n",
        _function("gamma_jac", [X], list(sp.Matrix([gamma]).jacobian(M.x)),
                  "d gamma / dx (linearised Eq. 8), 7 entries."),
        "\n\n",
        _function("kinematics", [X, ("psi", None), Vv],
                  [M.psi_dot, M.north_dot, M.east_dot, M.h_dot],
                  "psi_dot, north_dot, east_dot, h_dot (height up)."),
        "\n\n",
        _function("rhs_q", [XQ, U, Vv, Pp], list(M.fq),
                  "The 9 derivatives with quaternion attitude (singularity-free)."),
        "\n\n",
        _function("outputs_q", [XQ, U, Vv, Pp],
                  [M.sin_gamma_q, sgq_dot, M.load_factor_q, M.cy_q],
                  "sin(gamma) (Eq. 8), its rate, load factor L/W, C_y (quaternion form)."),
        "\n\n",
        _function("ned_q", [XQ, Vv], [M.north_dot_q, M.east_dot_q, M.h_dot_q],
                  "north_dot, east_dot, h_dot (height up) from the quaternion."),
        "\n\n",
        *_trim_functions(_function, M, Vv, Pp),
        "\n\n",
        _function("trim_dphi", [Z, ("phi0", None), ("gamma0", None), Vv, Pp],
                  list(M.trim_residual.diff(M.trim_args[0])),
                  "d trim_residual / d phi0, 7 entries (bank as an unknown)."),
    ]
    return _HEADER + "".join(parts)


# -- the speed-free model: the same dynamics with V a state ----------------------

#: States of the speed-free model, Euler form: the constant-speed ones, then V.
FREE_STATE_NAMES = STATE_NAMES + ("V",)
#: States of the speed-free model with the attitude as a quaternion.
FREE_QSTATE_NAMES = QSTATE_NAMES + ("V",)
#: Parameters the speed-free model appends to ``PARAM_NAMES``: the drag
#: coefficient as a cubic in alpha, ``CD_0 + CD_1 alpha + ...``, the drag due to
#: sideslip ``CD_beta`` (the term ``CD_beta |beta|``, per rad), and the thrust
#: law ``T = T_0 + T_1 V`` [N, N s/m] (last: the thrust is ``P[-2]``, ``P[-1]``).
FREE_EXTRA_NAMES = tuple(f"CD_{k}" for k in range(MAX_POLY_TERMS)) + ("CD_beta", "T_0", "T_1")
#: Parameter vector of the speed-free model.
FREE_PARAM_NAMES = PARAM_NAMES + FREE_EXTRA_NAMES

GENERATED_FREE = Path(__file__).with_name("generated_free.py")


class FreeModel:
    """The speed-free model: Eqs. (1)-(8) of [1]_ with the speed V a state.

    Made from the expressions of :class:`Model` (the same derivation), with

    * the along-path force equation

      .. math:: \\dot V = \\frac{(T - D)\\cos\\beta + Y \\sin\\beta}{m} - g \\sin\\gamma,

      where ``D = qbar S (CD(alpha) + CD_beta |beta|)`` and the thrust
      ``T = T_0 + T_1 V`` act
      along the stability x-axis (the projection of the velocity on the
      plane of symmetry, ``(cos alpha, 0, sin alpha)`` in body axes),
      ``Y = qbar S C_y`` is the body side force of Eq. (2) and gamma is
      Eq. (8). Lift is normal to the velocity and does no work; the side
      force does, ``Y sin(beta)``, when there is sideslip;
    * the term that Eq. (2) drops at constant speed. From the body-axis
      velocity ``(u, v, w) = V (cos a cos b, sin b, sin a cos b)``,
      ``beta = asin(v / V)`` gives
      ``beta' = (v' - sin(beta) V') / (V cos(beta))``, which is Eq. (2)
      minus ``tan(beta) V' / V``. ``alpha = atan(w / u)`` gives
      ``alpha' = (u w' - w u') / (u^2 + w^2)``, in which V' does not appear
      and forces along the stability x-axis cancel: Eq. (1) holds
      unchanged. Eqs. (3)-(7) do not involve V'. With V' = 0 the model is
      therefore exactly the constant-speed model of [1]_
      (:func:`body_axis_derivation` checks all of this symbolically);
    * the drag due to sideslip ``CD_beta |beta|`` (light aircraft carry one:
      JSBSim's Cessnas 0.17 per rad). It is not differentiable at beta = 0.
      The exact Jacobians take ``d|beta|/dbeta = sign(beta)``, which is 0 at
      beta = 0 (sympy's derivative of ``Abs``; the generated module's
      ``corner_sign``, numpy's ``sign`` but 0 within :data:`BETA_CORNER` of
      beta = 0 too, where a symmetric aircraft's trim puts its sideslip to
      round-off): the mean of the two one-sided slopes, which is what a
      central difference gives (JSBSim's linearisation, the importer's
      probes), and the only value that keeps the linear model of a symmetric
      trim (beta = 0) mirror-symmetric, wings level its lateral and
      longitudinal motions uncoupled, as without the term. Off beta = 0
      (every asymmetric aircraft's turn) the Jacobian is the exact
      derivative. The compiled kernel integrates the nonlinear equations
      only, with ``abs(beta)``.

    Attributes
    ----------
    x, xq : list of Symbol
        ``FREE_STATE_NAMES``, ``FREE_QSTATE_NAMES``.
    u : list of Symbol
    P : list of Symbol
        ``FREE_PARAM_NAMES``.
    f, fq : Matrix, shape (8, 1), (10, 1)
        Right-hand sides, Euler and quaternion forms.
    V_dot, V_dot_q : Expr
        The along-path force equation in either form.
    thrust, drag : Expr
        T [N] and D [N].
    CD : Expr
        The drag coefficient, ``CD(alpha) + CD_beta |beta|``.
    """

    def __init__(self, M: Model):
        V = M.V
        extra = sp.symbols(FREE_EXTRA_NAMES, real=True)
        self.base = M
        self.V = V
        self.u = M.u
        self.x = M.x + [V]
        self.xq = M.xq + [V]
        self.P = M.P + list(extra)
        par = dict(M.par, **dict(zip(FREE_EXTRA_NAMES, extra)))
        alpha, beta = M.x[0], M.x[1]
        m, S, rho, g = par["m"], par["S"], par["rho"], par["g"]
        cd = [par[f"CD_{k}"] for k in range(MAX_POLY_TERMS)]
        CD = cd[-1]
        for c in reversed(cd[:-1]):
            CD = c + alpha * CD
        CD = CD + par["CD_beta"] * sp.Abs(beta)
        qbar = rho * V**2 / 2
        self.CD = CD
        self.drag = qbar * S * CD
        self.thrust = par["T_0"] + par["T_1"] * V

        def v_dot(cy, sin_gamma):
            return (((self.thrust - self.drag) * sp.cos(beta) + qbar * S * cy * sp.sin(beta)) / m
                    - g * sin_gamma)

        self.V_dot = v_dot(M.coeffs["Cy"], M.sin_gamma)
        self.V_dot_q = v_dot(M.cy_q, M.sin_gamma_q)
        # beta' = Eq. (2) - tan(beta) V'/V; the other rows are those of Model.
        self.f = sp.Matrix([M.f[0], M.f[1] - sp.tan(beta) * self.V_dot / V]
                           + list(M.f[2:]) + [self.V_dot])
        self.fq = sp.Matrix([M.fq[0], M.fq[1] - sp.tan(beta) * self.V_dot_q / V]
                            + list(M.fq[2:]) + [self.V_dot_q])


@lru_cache(maxsize=1)
def build_free_model() -> FreeModel:
    """The speed-free symbolic model (built once per process)."""
    return FreeModel(build_model())


def body_axis_derivation():
    """alpha', beta', V' derived from the body-axis force equations, symbolically.

    The body-axis velocity ``(u, v, w) = V (cos a cos b, sin b, sin a cos b)``
    obeys ``u' = r v - q w + X/m + g gx`` (and cyclic), with the force
    ``(X, Y, Z) = F (cos a, 0, sin a) + L (sin a, 0, -cos a) + (0, Y, 0)``:
    an along-path force F = T - D on the stability x-axis, the lift L
    normal to it in the plane of symmetry, the body side force Y.

    Returns
    -------
    dict
        ``derived``: the exact alpha', beta', V' (from ``alpha = atan(w/u)``,
        ``beta = asin(v/V)``, ``V V' = u u' + v v' + w w'``); ``model``: the
        same three written as :class:`FreeModel` writes them (Eq. (1), Eq. (2)
        minus ``tan(beta) V'/V``, the along-path equation); ``paper``: Eqs.
        (1)-(2) of [1]_ at constant speed; ``symbols``. Their differences
        simplify to zero (tests/model/test_speed_free.py).
    """
    a, b, p, q, r, gx, gy, gz = sp.symbols("alpha beta p q r g_x g_y g_z", real=True)
    V, m, g = sp.symbols("V m g", positive=True)
    F, L, Y = sp.symbols("F L Y", real=True)
    u, v, w = V * sp.cos(a) * sp.cos(b), V * sp.sin(b), V * sp.sin(a) * sp.cos(b)
    X = F * sp.cos(a) + L * sp.sin(a)
    Z = F * sp.sin(a) - L * sp.cos(a)
    ud = r * v - q * w + X / m + g * gx
    vd = p * w - r * u + Y / m + g * gy
    wd = q * u - p * v + Z / m + g * gz
    Vd = (u * ud + v * vd + w * wd) / V
    alpha_d = (u * wd - w * ud) / (u**2 + w**2)
    beta_d = (vd - sp.sin(b) * Vd) / (V * sp.cos(b))
    sin_gamma = -(gx * sp.cos(b) * sp.cos(a) + gy * sp.sin(b) + gz * sp.cos(b) * sp.sin(a))
    # [1] Eqs. (1)-(2) with C_L = L / (qbar S), C_y = Y / (qbar S): k C_L = L / (m V).
    eq1 = q + ((-g / V * gx - r * sp.sin(b)) * sp.sin(a) + (g / V * gz - p * sp.sin(b)) * sp.cos(a)
               - L / (m * V)) / sp.cos(b)
    eq2 = p * sp.sin(a) - r * sp.cos(a) + (Y / (m * V) + g / V * gy) / sp.cos(b)
    Vd_model = (F * sp.cos(b) + Y * sp.sin(b)) / m - g * sin_gamma
    return {"derived": (alpha_d, beta_d, Vd),
            "model": (eq1, eq2 - sp.tan(b) * Vd_model / V, Vd_model),
            "paper": (eq1, eq2),
            "symbols": dict(alpha=a, beta=b, V=V, F=F, L=L, Y=Y, g_x=gx, g_y=gy, g_z=gz)}


_HEADER_FREE = '''"""GENERATED by spiralctl/model/symbolic.py from the sympy model (speed free). No edits.

The speed-free model: the dynamics of spiralctl/model/generated.py with the speed
V the last state, the along-path force equation, drag CD(alpha) + CD_beta |beta|
and the thrust law T = T_0 + T_1 V (parameters FREE_PARAM_NAMES: PARAM_NAMES,
then CD_0..CD_3, CD_beta, T_0, T_1). Regenerate with ``python -m spiralctl.model.symbolic``;
tests/model/test_speed_free.py checks that this file is what the model gives.
Every function is plain numpy and broadcasts like those of generated.py.
"""
# fmt: off
# flake8: noqa
from numpy import sin, cos, tan, arcsin, sqrt, sign, where

#: |beta| [rad] within which d|beta|/dbeta is 0, as at beta = 0 (the round-off of a
#: symmetric trim's sideslip; spiralctl/model/symbolic.py, BETA_CORNER).
BETA_CORNER = %r


def corner_sign(x):
    """d|x|/dx: the sign of x, 0 within BETA_CORNER of x = 0 (the mean of the sides)."""
    return where(abs(x) > BETA_CORNER, sign(x), 0.0)

''' % BETA_CORNER


def generate_free() -> str:
    """Source text of ``spiralctl/model/generated_free.py`` (deterministic)."""
    F = build_free_model()
    M = F.base
    X = ("x", [str(s) for s in F.x])
    XQ = ("x", [str(s) for s in F.xq])
    U = ("u", [str(s) for s in F.u])
    Pp = ("P", [str(s) for s in F.P])
    A = F.f.jacobian(F.x)
    B = F.f.jacobian(F.u)
    gamma = sp.asin(M.sin_gamma)
    sg_dot = (sp.Matrix([M.sin_gamma]).jacobian(F.x) * F.f)[0]
    cos_gamma = sp.sqrt(1 - M.sin_gamma**2)
    sgq_dot = (sp.Matrix([M.sin_gamma_q]).jacobian(F.xq) * F.fq)[0]
    nx, nq = len(F.x), len(F.xq)
    parts = [
        f"STATE_NAMES = {tuple(str(s) for s in F.x)!r}\n",
        f"QSTATE_NAMES = {tuple(str(s) for s in F.xq)!r}\n",
        f"INPUT_NAMES = {tuple(str(s) for s in F.u)!r}\n",
        f"PARAM_NAMES = {tuple(str(s) for s in F.P)!r}\n\n\n",
        _function("rhs", [X, U, Pp], list(F.f),
                  f"Eqs. (1)-(7) and the along-path force equation: the {nx} derivatives."),
        "\n\n",
        _function("jac_x", [X, U, Pp], list(A),
                  f"A = df/dx, row-major, {nx * nx} entries."),
        "\n\n",
        _function("jac_u", [X, U, Pp], list(B),
                  f"B = df/du, row-major, {nx * 3} entries."),
        "\n\n",
        _function("outputs", [X, U, Pp],
                  [gamma, sg_dot / cos_gamma, M.load_factor, M.coeffs["Cy"], F.thrust, F.drag],
                  "gamma (Eq. 8), gamma_dot, load factor L/W, C_y, thrust T [N], drag D [N]."),
        "\n\n",
        _function("gamma_jac", [X], list(sp.Matrix([gamma]).jacobian(F.x)),
                  f"d gamma / dx (linearised Eq. 8), {nx} entries."),
        "\n\n",
        _function("rhs_q", [XQ, U, Pp], list(F.fq),
                  f"The {nq} derivatives with quaternion attitude (singularity-free)."),
        "\n\n",
        _function("outputs_q", [XQ, U, Pp],
                  [M.sin_gamma_q, sgq_dot, M.load_factor_q, M.cy_q, F.thrust, F.drag],
                  "sin(gamma) (Eq. 8), its rate, load factor L/W, C_y, thrust T [N], drag D "
                  "[N] (quaternion form)."),
        "\n\n",
        _function("ned_q", [XQ], [M.north_dot_q, M.east_dot_q, M.h_dot_q],
                  "north_dot, east_dot, h_dot (height up) from the quaternion state."),
    ]
    return _HEADER_FREE + "".join(parts)


GENERATED_SCALAR_FREE = Path(__file__).with_name("generated_scalar_free.py")


def generate_scalar_free() -> str:
    """Source text of ``spiralctl/model/generated_scalar_free.py``: the scalar form of the
    speed-free quaternion model, as :func:`generate_scalar` for the constant-speed one
    (for a compiled kernel; V is state 9, the parameters ``FREE_PARAM_NAMES``)."""
    F = build_free_model()
    M = F.base
    XQ = ("x", [str(s) for s in F.xq])
    U = ("u", [str(s) for s in F.u])
    Pp = ("P", [str(s) for s in F.P])
    sgq_dot = (sp.Matrix([M.sin_gamma_q]).jacobian(F.xq) * F.fq)[0]
    parts = [
        f"N_PARAMS = {len(F.P)}\n\n\n",
        _scalar_function("rhs_q", [XQ, U, Pp], list(F.fq),
                         "The 10 derivatives (quaternion attitude, V last) of the speed-free "
                         "model."),
        "\n\n",
        _scalar_function("outputs_q", [XQ, U, Pp],
                         [M.sin_gamma_q, sgq_dot, M.load_factor_q, F.thrust, F.drag],
                         "sin(gamma) (Eq. 8), its rate, load factor L/W, thrust T [N], drag D "
                         "[N]."),
        "\n\n",
        _scalar_function("rhs_outputs_q", [XQ, U, Pp],
                         list(F.fq) + [M.sin_gamma_q, sgq_dot, M.load_factor_q],
                         "rhs_q and the first three of outputs_q together (13 values: one "
                         "evaluation shares their common terms)."),
        "\n\n",
        _scalar_function("ned_q", [XQ], [M.north_dot_q, M.east_dot_q, M.h_dot_q],
                         "north_dot, east_dot, h_dot (height up)."),
    ]
    return _SCALAR_HEADER.replace("of the quaternion model", "of the speed-free quaternion "
                                  "model").replace("tests/model/test_symbolic.py",
                                                   "tests/model/test_speed_free.py") + "".join(parts)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    files = ((GENERATED, generate()), (GENERATED_SCALAR, generate_scalar()),
             (GENERATED_FREE, generate_free()), (GENERATED_SCALAR_FREE, generate_scalar_free()))
    if "--check" in argv:
        stale = [str(f) for f, text in files if not (f.exists() and f.read_text() == text)]
        print("up to date" if not stale else
              f"{', '.join(stale)} stale: run python -m spiralctl.model.symbolic")
        return 0 if not stale else 1
    from ..io.output import write_atomic

    for f, text in files:
        write_atomic(f, text, "output")
        print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
