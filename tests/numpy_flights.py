"""The numpy batch engine flying the law vectors: the tests' cross-check of the kernel.

:func:`numpy_flights` takes what :func:`spiralctl.law.law.kernel_flights` takes
(initial states, speeds, parameters, law vectors) and integrates the flights
with the numpy batch integrator (``tests/batch_integrator.py``) instead of the
compiled kernel, the controller evaluated by the plain-Python functions of
:mod:`spiralctl.law.rates` flight by flight. Passed as ``flights=`` to
:func:`spiralctl.law.law.law_cells` or ``delayed_cells``, it gives the maps of
the other integrator, whose classes must be the kernel's.
"""

import numpy as np

from batch_integrator import integrate_batch
from spiralctl.law import rates
from spiralctl.model import numeric as model
from spiralctl.model.flight import get_model


class VectorController:
    """An integrate_batch controller flying the law vectors `C` (N_LAW, n) from the
    controller states `xc0` (its states, then the clock if it has one)."""

    def __init__(self, C, xc0):
        self.C = np.asarray(C, float)
        self.x0 = np.asarray(xc0, float)
        self.n_states = self.x0.shape[0]
        self.own = int(self.C[rates.N_STATES, 0])
        self.law = self.C[rates.CONTROLLER, 0] == rates.LAW
        names = rates.LAW_NUMBERS if self.law else rates.PILOT_NUMBERS
        self.numbers = [dict(zip(names, map(float, c[:len(names)]))) for c in self.C.T]

    def derivative(self, x, xc, idx):
        f = rates.law_rates if self.law else rates.pilot_rates
        d = np.zeros((self.n_states, idx.size))
        for j, i in enumerate(idx):
            s = [float(v) for v in x[:7, j]] + [float(v) for v in xc[:self.own, j]]
            d[:self.own, j] = f(*s, **self.numbers[i])[:self.own]
            if self.C[rates.CLOCK, i] == 1.0:
                d[self.own, j] = 1.0
                if xc[self.own, j] < self.C[rates.T_ENGAGE, i]:
                    d[:self.own, j] = 0.0
        return d

    def output(self, x, xc, idx):
        return xc[:3]


def numpy_flights(y0, V, P, C, *, T, alpha_stop, rtol, atol, h_max, phi_level):
    """:func:`spiralctl.law.law.kernel_flights` by the numpy batch engine."""
    C = np.asarray(C, float)
    nc = int(C[rates.N_STATES, 0] + C[rates.CLOCK, 0])
    nq = y0.shape[0] - nc
    x = model.euler_state(y0[:9])[0][:7]
    x[5] = C[rates.PHI0]  # (the bank of the trim as given, as the kernel reads it)
    mdl = get_model("speed-free" if nq == 10 else None)
    xs = np.concatenate([x, y0[9:10]]) if nq == 10 else x
    return integrate_batch(xs, None, V, P, T, alpha_stop=alpha_stop,
                           controller=VectorController(C, y0[nq:]), phi_level=phi_level,
                           rtol=rtol, atol=atol, h_max=h_max, model=mdl)
