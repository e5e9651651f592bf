"""Why the imported c172p's spiral-path mode is 3 % off JSBSim's: the term the model drops.

JSBSim's constant-speed linearisation (:func:`spiralctl.jsbsim.flight.jsbsim_linearize`)
is exact for JSBSim held at constant speed by a force along the velocity: its
beta-dot keeps the -tan(beta) V'/V term of the free accelerations. The paper's
constant-speed beta-dot equation does not have it. This script linearises
JSBSim both ways at the cross-check's turn (default c172p, 35 m/s, 40 deg)
and prints each mode's relative gap (real part) to spiralctl's, then, with
the term dropped, swaps each element of spiralctl's A into JSBSim's and
prints the six that move the spiral-path root most.

Usage: python benchmarks/jsbsim_spiral_gap.py [NAME V PHI_DEG]
"""
import math, warnings, numpy as np
from spiralctl.jsbsim.importer import import_jsbsim, loader_knows_new_terms
from spiralctl.aircraft.aircraft_file import parse_aircraft
from spiralctl.jsbsim.flight import JSBSimModel, jsbsim_trim
from spiralctl.model.trim import trim
from spiralctl.analysis.modes import modes, mode_table
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
argv = sys.argv[1:] or ["c172p", "35", "40"]
name, V, phi = argv[0], float(argv[1]), math.radians(float(argv[2]))
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    r = import_jsbsim(name, None, V=V, altitude=1000.0, new_terms=loader_knows_new_terms(), match_turn=(phi, None))
    ac = parse_aircraft(r.text, "x")
m = JSBSimModel(name, 1000.0)
g0 = trim(ac, V, phi, math.radians(-8))
jt = jsbsim_trim(m, V, phi, None, {k: getattr(g0, k) for k in ("alpha","beta","theta","psi_dot","delta_e","delta_a","delta_r")})
turn = trim(ac, V, phi, jt.gamma)
def lin(drop):
    def f(x):
        al, be, p, q, r, ph, th = x
        m.fdm.command(*jt.cmd); m.fdm.set(m.force_prop, 0.0)
        m.fdm.state(al, be, V=jt.V, p=p, q=q, r=r, phi=ph, theta=th, hold=False)
        g = m.fdm.get
        u, v, w = g("velocities/u-fps"), g("velocities/v-fps"), g("velocities/w-fps")
        ud, vd, wd, pd, qd, rd = m.accelerations()
        Vt = math.sqrt(u*u+v*v+w*w); Vd = (u*ud+v*vd+w*wd)/Vt
        ad = (u*wd-w*ud)/(u*u+w*w)
        bd = (vd*Vt - (0 if drop else v*Vd))/(Vt*math.sqrt(u*u+w*w))
        phd = p+(q*math.sin(ph)+r*math.cos(ph))*math.tan(th); thd = q*math.cos(ph)-r*math.sin(ph)
        return np.array([ad,bd,pd,qd,rd,phd,thd])
    x0 = jt.x; A = np.empty((7,7)); h=1e-5
    for j in range(7):
        xp, xm = x0.copy(), x0.copy(); xp[j]+=h; xm[j]-=h
        A[:,j]=(f(xp)-f(xm))/(2*h)
    return A
ms = {mm.name: mm.eigenvalue for mm in mode_table(turn).modes}
for drop in (False, True):
    A = lin(drop)
    mj = {mm.name: mm.eigenvalue for mm in modes(A)}
    print("drop V' term" if drop else "exact held  ", {k: f"{100*abs(ms[k].real-v.real)/abs(v.real):.2f}%" for k, v in mj.items() if k in ms})
from spiralctl.analysis.linear import about_turn
As = np.asarray(about_turn(turn).A, float)
Aj = lin(True)
names = ["alpha","beta","p","q","r","phi","theta"]
def spiral(A):
    return [mm.eigenvalue for mm in modes(A) if mm.name == "spiral-path"][0].real
s0, ss = spiral(Aj), spiral(As)
print("jsb(dropped)", s0, "spiralctl", ss)
eff = []
for i in range(7):
    for j in range(7):
        B = Aj.copy(); B[i, j] = As[i, j]
        try: eff.append((abs(spiral(B)-s0), names[i], names[j], Aj[i,j], As[i,j]))
        except Exception: pass
for e in sorted(eff, reverse=True)[:6]:
    print(f"d{e[1]}'/d{e[2]}: jsb {e[3]:.5g} spiralctl {e[4]:.5g} moves spiral by {e[0]:.3g} ({100*e[0]/abs(s0):.2f} %)")
