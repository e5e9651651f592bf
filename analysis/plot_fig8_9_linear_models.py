"""
Figures 8-9: the linear models against the nonlinear response
=============================================================

The -5 deg elevator step of the Fig. 4 case (V = 35 m/s, phi0 = 40 deg,
gamma0 = -11.5 deg), integrated with the nonlinear model and with the two
linear models of Sec. V: about the equilibrium gliding turn (Fig. 8) and
about the longitudinal quasi-equilibrium, with its constant forcing
f(x1, u1) (Fig. 9). The metric is the RMS error of gamma over 0-10 s.
"""

# %%
import math

from spiralctl import default_aircraft, trim
from spiralctl.analysis.linear import compare_linear
from spiralctl.plotting.plotting import linear_comparison_figure

turn = trim(default_aircraft(), 35.0, math.radians(40), math.radians(-11.5))
cmp = compare_linear(turn, math.radians(-5), 20.0)
for key, what in (("turn", "gliding turn"), ("qe", "quasi-equilibrium")):
    print(f"linear about the {what}: RMS error of gamma over 0-10 s = "
          f"{math.degrees(cmp.rms[key]['gamma']):.2f} deg")
print(f"ratio: {cmp.rms_ratio('gamma'):.2f}")

# %%
fig8 = linear_comparison_figure(cmp, "turn")  # paper Fig. 8

# %%
fig9 = linear_comparison_figure(cmp, "qe")  # paper Fig. 9
