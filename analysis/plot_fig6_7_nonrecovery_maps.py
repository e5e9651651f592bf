"""
Figures 6-7: the non-recovery domains
=====================================

For every equilibrium gliding turn of a (phi0, gamma0) grid, the elevator
steps that keep alpha below the stall are searched, and the cell is
classified by the criterion of Eq. (21): recovered, not recovered, stall
limited (a larger pull would recover, but stalls first), trim infeasible.
Paper Fig. 6 is the map at 35 m/s; Fig. 7 puts the boundaries at 30 and
35 m/s on one axes: recovery becomes harder for steeper glides, larger
banks and lower speed.
"""

# %%
# The batch engine classifies the whole grid at once (a few seconds).
import math

import numpy as np

from spiralctl import default_aircraft
from spiralctl.maps.recovery import grid, recovery_map
from spiralctl.plotting.plotting import map_figure

ac = default_aircraft()
phi = grid(*np.radians([0.0, 70.0, 1.0]))
gamma = grid(*np.radians([-25.0, 0.0, 0.5]))
table = recovery_map(ac, [30.0, 35.0], phi, gamma)
for V in (30.0, 35.0):
    sel = table.V == V
    counts = {c: int(np.sum(table.classification[sel] == c)) for c in table.counts()}
    print(f"V = {V:g} m/s:", ", ".join(f"{k} {v}" for k, v in counts.items()))

# %%
# Figure 6: the map at 35 m/s.
import dataclasses  # noqa: E402

from spiralctl.maps.recovery import RECOVERY_FIELDS  # noqa: E402

at35 = dataclasses.replace(table, **{k: getattr(table, k)[table.V == 35.0]
                                     for k in RECOVERY_FIELDS})
fig6 = map_figure(at35)

# %%
# Figure 7: both speeds' boundaries.
fig7 = map_figure(table)
print(f"the Fig. 4 cell (40 deg, -11.5 deg) lies in the domain at 35 m/s: "
      f"{at35.classification[np.argmin(np.hypot(at35.phi - math.radians(40), at35.gamma - math.radians(-11.5)))]}")
