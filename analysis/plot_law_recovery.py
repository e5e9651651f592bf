"""
Beyond the paper: the roll-levelling recovery law
=================================================

The pilot's rule "level the wings, then pull" as a control law designed with
python-control (LQR on aileron and rudder over beta, p, r, phi; an
alpha-tracking pull-up blended in as the bank falls; rate-limited servos),
flown on the nonlinear model from the gliding turn of Fig. 4, where the
elevator alone dives.
"""

# %%
import math

from spiralctl import default_aircraft, trim
from spiralctl.analysis.simulate import simulate
from spiralctl.law import law as recovery_law
from spiralctl.plotting.plotting import recovery_figure

ac = default_aircraft()
turn = trim(ac, 35.0, math.radians(40), math.radians(-11.5))
law = recovery_law.design(ac)
elev = simulate(turn, math.radians(-5), 20.0)
flown = recovery_law.fly(law, turn, 20.0)
for name, r in (("elevator only", elev), ("recovery law", flown)):
    s = recovery_law.summary(r)
    print(f"{name:14s} recovered {s['recovered']!s:5s} height lost {s['height_lost_m']:6.1f} m, "
          f"wings level at {s['t_wings_level']} s")

# %%
# Closed-loop eigenvalues of the lateral design model.
print("lateral, with the law:", recovery_law.closed_loop_eigenvalues(law)["lateral"])

# %%
fig = recovery_figure([elev, flown], ["elevator only (-5 deg step)", "recovery law"],
                      alpha_stall=ac.alpha_stall,
                      title="Beyond the paper: the Fig. 4 case by elevator only and by the law")
