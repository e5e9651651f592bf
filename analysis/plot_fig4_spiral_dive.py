"""
Figure 4: the spiral dive, and Figure 5: the recovery
=====================================================

The same -5 deg elevator step from two gliding turns at V = 35 m/s and
40 deg bank: from gamma0 = -11.5 deg the pull first reduces the descent,
then the spiral divergence takes over and the aircraft dives (paper Fig. 4);
from gamma0 = -0.5 deg it climbs (paper Fig. 5).
"""

# %%
import math

from spiralctl import default_aircraft, trim
from spiralctl.analysis.simulate import simulate
from spiralctl.plotting.plotting import response_figure

ac = default_aircraft()
responses = []
for gamma0 in (-11.5, -0.5):
    turn = trim(ac, 35.0, math.radians(40), math.radians(gamma0))
    responses.append(simulate(turn, math.radians(-5), 20.0))
    r = responses[-1]
    print(f"gamma0 = {gamma0:5.1f} deg: recovered = {r.recovered}, "
          f"min gamma = {math.degrees(r.gamma.min()):.1f} deg")

# %%
fig = response_figure(responses, labels=["gamma0 = -11.5 deg (Fig. 4)",
                                         "gamma0 = -0.5 deg (Fig. 5)"],
                      title="Paper Figs. 4-5: -5 deg elevator step, V = 35 m/s, phi0 = 40 deg")
