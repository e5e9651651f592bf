"""
The paper's missing data bounded: readings consistent with what it says
========================================================================

The paper gives no Cnb, prints the alpha term of Cnr illegibly, and states
neither alpha_stall nor the horizon T of its maps. :mod:`spiralctl.analysis.study`
draws readings of those four unknowns (a Latin hypercube over their
plausible ranges), and keeps the readings under which every statement the
paper makes holds: the Fig. 4 pull dives, the Fig. 5 pull recovers, recovery
is harder with bank, with a steeper glide and at lower speed, and Cs
(Eq. 17) is negative. The shipped reading is tested first. This example
draws a few readings (``spiralctl reproduce`` draws 48); the docs page "The
paper's missing data, bounded" gives the full study's numbers.
"""

# %%
import numpy as np

from spiralctl import default_aircraft
from spiralctl.analysis.study import STATEMENTS, UNKNOWNS, Reading, draw_readings, study
from spiralctl.plotting.plotting import study_figure

ac = default_aircraft()
shipped = Reading(Cnb=float(ac.aero["Cnb"][0]),
                  Cnr_1=float((list(ac.aero["Cnr"]) + [0.0])[1]),
                  alpha_stall=ac.alpha_stall, T=20.0)
res = study(ac, [shipped] + draw_readings(6, seed=0))

# %%
# Which statements each reading meets (the first row is the shipped reading).
print("reading " + " ".join(f"{s[:18]:>18}" for s in STATEMENTS))
for i in range(len(res.holds)):
    print(f"{i:7d} " + " ".join(f"{'yes' if h else 'no':>18}" for h in res.holds[i]))
print("consistent:", int(res.consistent.sum()), "of", len(res.consistent))
for k, (lo, hi) in res.ranges().items():
    print(f"{k} over the consistent readings: {lo:.4g} to {hi:.4g} {UNKNOWNS[k][2]}")

# %%
# The boundary of non-recovery of each consistent reading, with the shipped
# reading's.
fig = study_figure(res, default_boundary=res.boundary[0, 1])
