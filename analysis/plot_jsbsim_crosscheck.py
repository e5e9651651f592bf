"""
Validation: the same pull in JSBSim and in spiralctl
====================================================

The Cessna 172P of JSBSim's bundled aircraft is imported into a spiralctl
aircraft file (``spiralctl import-jsbsim c172p``: probed at 35 m/s, engine
off, every derivative fitted over the flown alpha range), trimmed in a
40 deg gliding turn in both (JSBSim by Newton's method on its own
accelerations, the glide angle free), and the -5 deg elevator step of the
paper's Fig. 4 is flown three times: in JSBSim with the speed held by a
force along the velocity (the constant-speed idealisation of the paper,
nothing else), in JSBSim with the speed free, and in spiralctl.
"""

# %%
import math
import warnings

from spiralctl.aircraft.aircraft_file import parse_aircraft
from spiralctl.jsbsim.crosscheck import crosscheck, match_modes
from spiralctl.jsbsim.importer import import_jsbsim, loader_knows_new_terms
from spiralctl.plotting.plotting import crosscheck_figure

with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    imported = import_jsbsim("c172p", None, V=35.0, new_terms=loader_knows_new_terms())
for w in caught:
    print("import warning:", w.message)
ac = parse_aircraft(imported.text, "c172p (imported)")
cc = crosscheck(ac, "c172p", 35.0, math.radians(40), None, math.radians(-5), 20.0)

print(f"JSBSim free glide at V = 35 m/s, phi = 40 deg: gamma0 = "
      f"{math.degrees(cc.jsbsim_trim.gamma):.2f} deg")
print(f"{'mode':<16} {'JSBSim (constant V)':>22} {'spiralctl':>22}")
for a, b in match_modes(cc.modes_jsbsim, cc.modes_spiralctl):
    print(f"{a.name:<16} {a.eigenvalue.real:>10.4f} {abs(a.eigenvalue.imag):>+10.4f}j "
          f"{b.eigenvalue.real:>10.4f} {abs(b.eigenvalue.imag):>+10.4f}j")
for label, s in cc.summaries.items():
    print(f"{label:<28} bank max {s['bank_max_deg']:6.2f} deg, gamma min "
          f"{s['gamma_min_deg']:6.2f} deg, height lost {s['height_lost_m']:6.1f} m")

# %%
# The three histories overlaid (solid: JSBSim with the speed held; dotted:
# JSBSim with the speed free; dashed: spiralctl).
fig = crosscheck_figure(cc)

# %%
# The fleet
# ---------
# Every bundled aircraft of :data:`spiralctl.jsbsim.crosscheck.FLEET`, each at a
# gliding turn it can fly, imported at that speed and cross-checked the same
# way: the largest relative gap over the modes (real or imaginary part),
# then the peak bank and the lowest glide angle, JSBSim with the speed held
# against spiralctl.
from spiralctl.jsbsim.crosscheck import fleet  # noqa: E402

print(f"{'aircraft':<8} {'V':>4} {'phi0':>5} {'gamma0':>7} {'mode gap':>22} "
      f"{'bank max J/S':>14} {'gamma min J/S':>15}")
for r in fleet():
    print(f"{r['aircraft']:<8} {r['V']:>4g} {r['phi_deg']:>5g} {r['gamma0_deg']:>7.2f} "
          f"{100 * r['mode_gap_max']:>6.1f} % {r['mode_gap_worst']:>13} "
          f"{r['bank_max_held']:>6.1f}/{r['bank_max_spiralctl']:<6.1f} "
          f"{r['gamma_min_held']:>7.1f}/{r['gamma_min_spiralctl']:<6.1f}")
