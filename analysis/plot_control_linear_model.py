"""
The linear model as a python-control system: step, Bode, LQR
=============================================================

:func:`spiralctl.analysis.linear.about_turn` returns a
:class:`~spiralctl.analysis.linear.LinearModel`, which *is* a
``control.StateSpace``: the exact Jacobians of Eqs. (1)-(8) about the
gliding turn, in deviations from the trim, with named signals (states alpha,
beta, p, q, r, phi, theta; inputs delta_e, delta_a, delta_r; outputs the
states and gamma), and the trim kept beside the matrices (``x0``, ``u0``,
``turn``). python-control's functions take it as it is.

Units: the signals are SI, angles in rad and rates in rad/s
(:data:`~spiralctl.analysis.linear.SIGNAL_UNITS`). A ratio of two angles is
the same in rad/rad and deg/deg, so the response to a 1 deg step of a
surface, in deg, is the unit-step response as python-control returns it.
The case is the Fig. 4 turn: V = 35 m/s, phi0 = 40 deg, gamma0 = -11.5 deg.
"""

# %%
# The model, its named signals and its modes
# ------------------------------------------
import math

import control
import matplotlib.pyplot as plt
import numpy as np

from spiralctl import default_aircraft, trim
from spiralctl.analysis.linear import about_turn

turn = trim(default_aircraft(), 35.0, math.radians(40), math.radians(-11.5))
lm = about_turn(turn)
print(f"{type(lm).__name__} {lm.name!r} is a control.StateSpace: "
      f"{isinstance(lm, control.StateSpace)}")
print("states: ", {s: lm.units[s] for s in lm.state_labels})
print("inputs: ", {s: lm.units[s] for s in lm.input_labels})
print("outputs:", lm.output_labels)
wn, zeta, poles = control.damp(lm, doprint=False)
for w, z, p in sorted(zip(wn, zeta, poles), key=lambda e: -e[0]):
    if p.imag >= 0:
        print(f"pole {p.real:8.4f} {p.imag:+8.4f}j rad/s   wn {w:6.3f} rad/s   zeta {z:6.3f}")

# %%
# Step responses to a 1 deg aileron and a 1 deg rudder step
# ---------------------------------------------------------
# ``control.step_response(lm, T)`` gives every output for every input:
# ``outputs[i_out, i_in, k]``; the named indices pick the signals.
T = np.linspace(0.0, 10.0, 501)
resp = control.step_response(lm, T)
panels = [("beta", "deg"), ("p", "deg/s"), ("r", "deg/s"), ("phi", "deg")]
fig, axs = plt.subplots(2, 2, figsize=(9, 6), sharex=True, layout="constrained")
for ax, (name, unit) in zip(axs.flat, panels):
    for surface, style in (("delta_a", "-"), ("delta_r", "--")):
        y = resp.outputs[lm.output_index[name], lm.input_index[surface]]
        ax.plot(resp.time, y, style, label=f"1 deg {surface} step")
    ax.set_ylabel(f"{name} - {name}0 [{unit}]")
    ax.grid(True, alpha=0.4)
for ax in axs[1]:
    ax.set_xlabel("time [s]")
axs[0, 0].legend()
fig.suptitle("control.step_response(about_turn(turn)): lateral response about the Fig. 4 turn")

# %%
# Bode plot of the roll response to the aileron
# ---------------------------------------------
# A subsystem by named indices, ``lm[output, input]``, is a plain
# ``control.StateSpace``; ``control.bode_plot`` draws it. p / delta_a is in
# (rad/s)/rad = 1/s, phi / delta_a in rad/rad.
omega = np.logspace(-2, 2, 400)
roll = [lm[lm.output_index[o], lm.input_index["delta_a"]] for o in ("p", "phi")]
for sys, o in zip(roll, ("p", "phi")):
    sys.name = f"{o} / delta_a"
cplt = control.bode_plot(roll, omega, dB=True, deg=True, Hz=False, wrap_phase=True,
                         title="Bode plot of the roll response to the aileron (Fig. 4 turn)")
mag_ax, phase_ax = cplt.axes[:, 0]
mag_ax.set_ylabel("|p / delta_a| [dB re 1/s],\n|phi / delta_a| [dB re 1]")
phase_ax.set_ylabel("phase [deg]")
phase_ax.set_xlabel("frequency [rad/s]")
cplt.figure.set_size_inches(8, 6)

# %%
# LQR: holding the turn against a 10 deg bank disturbance
# -------------------------------------------------------
# ``control.lqr(lm, Q, R)`` with Bryson's weights (the inverse squares of
# acceptable deviations), then ``control.feedback`` closes the loop on the
# state outputs (gamma is not fed back). The closed loop is a plain
# ``control.StateSpace`` (the trim belongs to the model, not to the loop);
# the names are passed on. This regulator only holds the turn: it is not
# the recovery law of :mod:`spiralctl.law.law`.
dev = np.radians([2.0, 2.0, 10.0, 5.0, 5.0, 5.0, 5.0])  # alpha ... theta [rad, rad/s]
du = np.radians([5.0, 5.0, 5.0])  # delta_e, delta_a, delta_r [rad]
K, S, E = control.lqr(lm, np.diag(1 / dev**2), np.diag(1 / du**2))
Ky = np.hstack([K, np.zeros((3, 1))])  # outputs: the 7 states, then gamma
closed = control.feedback(lm, Ky, inputs=lm.input_labels, outputs=lm.output_labels,
                          states=lm.state_labels, name="LQR loop")
print("closed-loop poles:", np.array2string(np.sort_complex(closed.poles()), precision=3))
print("slowest open-loop pole:", np.round(poles[np.argmin(np.abs(poles.real))], 4))

x_init = np.zeros(7)
x_init[lm.state_index["phi"]] = math.radians(10.0)
T = np.linspace(0.0, 30.0, 1501)
free = control.initial_response(lm, T, x_init)
held = control.initial_response(closed, T, x_init)
u_held = -K @ held.states

fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True, layout="constrained")
for resp_, label in ((free, "open loop"), (held, "LQR loop")):
    axs[0].plot(T, np.degrees(resp_.outputs[lm.output_index["phi"]] + turn.phi), label=label)
    axs[1].plot(T, np.degrees(resp_.outputs[lm.output_index["gamma"]] + lm.gamma0), label=label)
for i, surface in enumerate(lm.input_labels):
    axs[2].plot(T, np.degrees(u_held[i] + lm.u0[i]), label=surface)
axs[0].set_ylabel("bank phi [deg]")
axs[1].set_ylabel("flight path gamma [deg]")
axs[2].set_ylabel("LQR surfaces [deg]")
axs[2].set_xlabel("time [s]")
for ax in axs:
    ax.grid(True, alpha=0.4)
    ax.legend(loc="best")
fig.suptitle("Linear model about the Fig. 4 turn, 10 deg bank disturbance:\n"
             "control.initial_response of the model and of control.feedback(model, K)")
