"""
Figure (Eq. 17): the spiral stability coefficient over speed and bank
=====================================================================

The paper's Sec. IV finds recovery harder at lower speed and larger bank, and
Cs = Clb Cnr - Cnb Clr (Eq. 17) negative, more negative at lower speed. Cs
depends on the flight condition only through the trim angle of attack, since
Clr = 0.1 + 1.2 alpha for the paper's aircraft. The gliding turns are trimmed
all at once on a grid of speed and bank (gamma0 = -5 deg); turns that need
alpha at or above alpha_stall are left blank.
"""

# %%
import math

import numpy as np

from spiralctl import default_aircraft
from spiralctl.plotting.plotting import spiral_coefficient_figure
from spiralctl.reproduce.reproduce import spiral_coefficient_grid

V = np.arange(26.0, 52.0, 2.0)
banks = np.radians([0, 20, 30, 40, 50, 60])
grid = spiral_coefficient_grid(default_aircraft(), V, banks, math.radians(-5))

# %%
# The table: Cs at each speed (rows) and bank (columns); NaN where stalled.
print("V [m/s] " + "".join(f"{b:>10.0f}" for b in np.degrees(banks)) + "   (phi0 [deg])")
for j, v in enumerate(V):
    print(f"{v:7.0f} " + "".join(f"{c:10.5f}" for c in grid.Cs[:, j]))

# %%
fig = spiral_coefficient_figure(grid)
