"""
The nonlinear model as a python-control nlsys: input_output_response
====================================================================

:func:`spiralctl.analysis.linear.nonlinear_system` returns Eqs. (1)-(8) as a
``control.nlsys`` built from an aircraft and a speed: states alpha, beta, p,
q, r, phi, theta; inputs delta_e, delta_a, delta_r (the absolute surface
deflections); outputs the states, gamma (Eq. 8), gamma_dot, the load
factor and C_y. The signals are SI, angles in rad and rates in rad/s
(:data:`~spiralctl.analysis.linear.SIGNAL_UNITS`); the speed is the
parameter ``"V"``.

``control.input_output_response`` integrates it for any input signal. Below,
the -5 deg elevator step of the Fig. 4 case (V = 35 m/s, phi0 = 40 deg,
gamma0 = -11.5 deg), against :func:`spiralctl.analysis.simulate.simulate` and
against the linear model about the turn; then an aileron pulse, an input
that ``simulate`` does not take.
"""

# %%
# The elevator step: the nlsys against simulate and the linear model
# ------------------------------------------------------------------
import math

import control
import matplotlib.pyplot as plt
import numpy as np

from spiralctl import default_aircraft, trim
from spiralctl.analysis.linear import about_turn, nonlinear_system
from spiralctl.analysis.simulate import simulate

ac = default_aircraft()
turn = trim(ac, 35.0, math.radians(40), math.radians(-11.5))
sys = nonlinear_system(ac, turn.V)
lm = about_turn(turn)
print(sys)

d_delta_e = math.radians(-5.0)
ref = simulate(turn, d_delta_e, 12.0, dt=0.02)
T = ref.t
U = np.repeat((turn.u + [d_delta_e, 0.0, 0.0])[:, None], T.size, axis=1)
nl = control.input_output_response(sys, T, U, turn.x, solve_ivp_method="DOP853",
                                   solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-11})
lin = control.forced_response(lm, T, U - turn.u[:, None])  # deviations from the trim
print(f"largest |x_nlsys - x_simulate| over 0-{T[-1]:g} s: "
      f"{np.max(np.abs(nl.states - ref.x)):.1e} rad")


def plot_three(title, T, runs):
    """phi, gamma [deg] and the load factor [-] of (label, outputs, style) runs."""
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True, layout="constrained")
    for label, y, style in runs:
        axs[0].plot(T, np.degrees(y["phi"]), style, label=label)
        axs[1].plot(T, np.degrees(y["gamma"]), style, label=label)
        if "load_factor" in y:
            axs[2].plot(T, y["load_factor"], style, label=label)
    axs[0].set_ylabel("bank phi [deg]")
    axs[1].set_ylabel("flight path gamma [deg]")
    axs[2].set_ylabel("load factor L/W [-]")
    axs[2].set_xlabel("time [s]")
    for ax in axs:
        ax.grid(True, alpha=0.4)
        ax.legend(loc="best")
    fig.suptitle(title)
    return fig


def named(resp, names, offset=None):
    """Output signals of a python-control response by name (plus the trim offset)."""
    out = {n: resp.outputs[resp.output_labels.index(n)] for n in names}
    return {n: v + offset[n] for n, v in out.items()} if offset else out


trim_values = {"phi": turn.phi, "gamma": lm.gamma0}
sim_out = {"phi": ref.phi, "gamma": ref.gamma}
fig = plot_three(
    "-5 deg elevator step from the Fig. 4 turn (V = 35 m/s, phi0 = 40 deg)",
    T, [("control.input_output_response(nlsys)", named(nl, ["phi", "gamma", "load_factor"]),
         "-"),
        ("spiralctl simulate", sim_out, "k:"),
        ("control.forced_response(about_turn(turn))",
         named(lin, ["phi", "gamma"], trim_values), "--")])

# %%
# An aileron pulse: an input signal that simulate does not take
# -------------------------------------------------------------
# -10 deg of aileron (against the bank) for 1.5 s from t = 1 s, the other
# surfaces at trim. The inputs are sampled on ``T``; input_output_response
# interpolates them linearly between the samples.
T = np.arange(0.0, 10.0 + 1e-9, 0.01)
U = np.repeat(turn.u[:, None], T.size, axis=1)
pulse = (T >= 1.0) & (T < 2.5)
U[sys.input_index["delta_a"], pulse] += math.radians(-10.0)
nl = control.input_output_response(sys, T, U, turn.x, solve_ivp_method="DOP853",
                                   solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-11,
                                                     "max_step": 0.01})
lin = control.forced_response(lm, T, U - turn.u[:, None])
i = nl.output_labels.index("phi")
print(f"bank after the pulse (t = {T[-1]:g} s): nlsys {math.degrees(nl.outputs[i, -1]):.1f} deg, "
      f"linear {math.degrees(lin.outputs[lm.output_index['phi'], -1] + turn.phi):.1f} deg")
fig = plot_three(
    "-10 deg aileron pulse (1 to 2.5 s) from the Fig. 4 turn",
    T, [("control.input_output_response(nlsys)", named(nl, ["phi", "gamma", "load_factor"]),
         "-"),
        ("control.forced_response(about_turn(turn))",
         named(lin, ["phi", "gamma"], trim_values), "--")])
