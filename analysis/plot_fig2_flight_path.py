"""
Figure 2: the gliding-turn flight path
======================================

The equilibrium gliding turn lies on a vertical cylinder (paper Fig. 2): at
constant speed, bank and glide angle the aircraft descends along a helix of
radius V cos(gamma0) / psi_dot. Drawn from ``Response.position`` (north, east,
height) of the nonlinear model, for one turn with the controls at trim, and
for the -5 deg elevator step of the spiral dive of Fig. 4 from the same turn.
"""

# %%
# The trim of the paper's Fig. 4 case and its turn.
import math

from spiralctl import default_aircraft, trim
from spiralctl.analysis.simulate import simulate
from spiralctl.plotting.plotting import flight_path_figure

turn = trim(default_aircraft(), 35.0, math.radians(40), math.radians(-11.5))
period = 2 * math.pi / turn.psi_dot
print(f"turn rate {math.degrees(turn.psi_dot):.2f} deg/s, one turn in {period:.1f} s, "
      f"radius {turn.turn_radius:.1f} m")

# %%
# One turn with the controls held at trim stays on the cylinder; the pull
# leaves it: the turn tightens and the descent steepens.
steady = simulate(turn, 0.0, 1.1 * period)
dive = simulate(turn, math.radians(-5), 20.0)
print(f"height lost in one turn: {-steady.position[2][-1]:.0f} m at trim, "
      f"{dive.height_lost:.0f} m in 20 s after the pull")
fig = flight_path_figure([steady, dive],
                         labels=["equilibrium gliding turn", "after a -5 deg elevator step"],
                         cylinder_radius=turn.turn_radius)
