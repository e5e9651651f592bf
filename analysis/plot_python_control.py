"""
Sec. V with python-control: the gliding turn by find_operating_point, then linearize
====================================================================================

:func:`spiralctl.analysis.linear.nonlinear_system` is the nonlinear model, Eqs. (1)-(8),
as a ``control.nlsys`` with outputs the seven states, gamma (Eq. 8),
gamma_dot, the load factor and the side-force coefficient C_y. That is
enough to pose the paper's equilibrium gliding turn, Eqs. (9)-(10), with
python-control's own solver and to linearise about it with python-control,
independently of :func:`spiralctl.model.trim.trim` and of the exact Jacobians.

The formulation that works is **square**: 9 unknowns and 9 equations.

- Unknowns: the six states other than the bank, and the three controls
  (the bank is fixed: ``state_indices=[phi]``).
- Equations: all seven state derivatives vanish (``deriv_indices``: Eqs. 1-5
  at rest, and phi_dot = theta_dot = 0, which makes p, q, r the rates of a
  turn about the vertical), and two outputs are set
  (``output_indices=[gamma, Cy]``: Eq. 8 gives gamma0 and Eq. 10, C_y = 0,
  coordinates the turn).
- ``root_method="hybr"`` solves it as a square root problem
  (scipy.optimize.root): here to 1e-16 rad in 23 evaluations. Without a
  ``root_method`` python-control 0.10 converges too, to about 2e-11 rad.
- Not square does not work: leave out the C_y condition and python-control
  warns that the number of constraints does not match the degrees of
  freedom, and its solver stops with a shape error (there would be a family
  of uncoordinated turns to choose from anyway).
"""

# %%
# The gliding turn of Fig. 4 by python-control, from a rough guess
# ----------------------------------------------------------------
import math

import control
import numpy as np

from spiralctl import default_aircraft
from spiralctl import trim
from spiralctl.analysis.linear import NONLINEAR_OUTPUT_NAMES, about_turn, nonlinear_system
from spiralctl.model import numeric as model
from spiralctl.plotting.plotting import eigenvalue_figure

ac = default_aircraft()
V, phi0, gamma0 = 35.0, math.radians(40), math.radians(-11.5)
sys = nonlinear_system(ac, V)

states, outputs = list(model.STATE_NAMES), list(NONLINEAR_OUTPUT_NAMES)
x_guess = np.array([0.12, 0.0, 0.0, 0.05, 0.05, phi0, 0.0])  # only phi is fixed
u_guess = np.array([-0.1, 0.0, 0.0])
y_target = np.zeros(len(outputs))
y_target[outputs.index("gamma")] = gamma0  # and Cy = 0

op = control.find_operating_point(
    sys, x_guess, u_guess, y_target,
    state_indices=[states.index("phi")],
    output_indices=[outputs.index("gamma"), outputs.index("Cy")],
    deriv_indices=list(range(len(states))),
    root_method="hybr", root_kwargs={"tol": 1e-12}, return_result=True)

ref = trim(ac, V, phi0, gamma0)
print(f"solver: {op.result.message.strip()} ({op.result.nfev} evaluations)")
print(f"{'':8} {'find_operating_point':>22} {'spiralctl trim':>16}")
for name, a, b in zip(states + list(model.INPUT_NAMES),
                      np.concatenate([op.states, op.inputs]), np.concatenate([ref.x, ref.u])):
    unit = "deg/s" if name in ("p", "q", "r") else "deg"
    print(f"{name:8} {math.degrees(a):18.10f} {unit:>5} {math.degrees(b):14.10f}")
diff = np.concatenate([op.states - ref.x, op.inputs - ref.u])
print(f"largest difference: {np.max(np.abs(diff)):.2e} rad")
y = dict(zip(outputs, op.outputs))
print(f"load factor {y['load_factor']:.6f} (trim: {ref.load_factor:.6f}), Cy {y['Cy']:.1e}, "
      f"gamma_dot {y['gamma_dot']:.1e} rad/s")

# %%
# Linearise with python-control, names kept
# -----------------------------------------
# ``copy_names=True`` keeps the state, input and output names of the
# nonlinear system on the linear one (python-control differences the model
# forward with eps = 1e-6; the exact Jacobian of the sympy model is
# :func:`spiralctl.analysis.linear.about_turn`).
lin = control.linearize(sys, op.states, op.inputs, copy_names=True)
print("states: ", lin.state_labels)
print("inputs: ", lin.input_labels)
print("outputs:", lin.output_labels)
exact = about_turn(ref)
print(f"max |A - A_exact| = {np.max(np.abs(lin.A - exact.A)):.1e}")
fig = eigenvalue_figure(
    {"control.linearize at find_operating_point": np.linalg.eigvals(lin.A),
     "exact Jacobian at spiralctl trim (about_turn)": np.linalg.eigvals(exact.A)},
    title="Modes about the Fig. 4 gliding turn (V = 35 m/s, phi0 = 40 deg, gamma0 = -11.5 deg)")
