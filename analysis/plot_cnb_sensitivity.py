"""
Beyond the paper: sensitivity of the boundary to Cnb
====================================================

The paper's table lost the directional stability derivative Cnb; the shipped
aircraft assumes 0.065. This sweep varies it over 0.04-0.09 (typical of the
class) and draws the non-recovery boundary of each value at 35 m/s, on a
coarser grid than Fig. 6 so the docs build stays quick.
"""

# %%
import math
import tempfile

import numpy as np

from spiralctl import default_aircraft
from spiralctl.maps.recovery import grid
from spiralctl.plotting.plotting import sweep_family_figure
from spiralctl.sweep.executors import run_sweep
from spiralctl.sweep.store import boundary, load
from spiralctl.sweep.variants import SweepSpec, Variant, variants_vary

ac = default_aircraft()
variants = [Variant("nominal")] + variants_vary(ac, "Cnb", grid(0.04, 0.09, 0.025))
spec = SweepSpec(ac, np.array([35.0]), np.radians(grid(0.0, 60.0, 3.0)),
                 np.radians(grid(-25.0, 0.0, 2.5)), variants=variants)
out = tempfile.mkdtemp(prefix="cnb-sweep-")
run_sweep(spec, out)
res = load(out)
for i, v in enumerate(variants):
    g, phi_b = boundary(res, i)
    print(f"{v.label:10s} boundary bank at gamma0 = -20, -10 deg: "
          f"{math.degrees(phi_b[np.argmin(abs(g - math.radians(-20)))]):.0f}, "
          f"{math.degrees(phi_b[np.argmin(abs(g - math.radians(-10)))]):.0f} deg")

# %%
fig = sweep_family_figure(res)
