"""
Figure 3: the flow of events of the spiral dive
===============================================

The paper's Fig. 3 is a block diagram of the chain of Sec. III: the pull
raises alpha (phase A, fast longitudinal motion); Clr grows with alpha, so
the rolling moment of the turn grows (Eqs. 13-14); roll, sideslip and yaw
feed each other when Cs < 0 (phase B, Eqs. 15-17); the bank grows and the
pitch attitude and flight-path angle fall (phase C, Eqs. 18-20).

Here the diagram is drawn above the time histories of the Fig. 4 case,
grouped by phase. The phase boundaries are computed from the response by
:func:`spiralctl.reproduce.reproduce.event_phases`: phase A ends when alpha has settled
(within 10 % of its change) at the longitudinal quasi-equilibrium; phase C
starts at the maximum of gamma, where the descent begins to steepen again.
"""

# %%
import math

from spiralctl import default_aircraft, trim
from spiralctl.analysis.simulate import simulate
from spiralctl.plotting.plotting import events_figure
from spiralctl.reproduce.reproduce import event_phases

turn = trim(default_aircraft(), 35.0, math.radians(40), math.radians(-11.5))
resp = simulate(turn, math.radians(-5), 20.0)
t_a, t_c = event_phases(resp)
print(f"phase A ends at {t_a:.2f} s; gamma peaks (phase C begins) at {t_c:.2f} s")

# %%
fig = events_figure(resp, t_a, t_c)
