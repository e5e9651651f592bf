"""The codes and columns every engine shares, defined once and read by name.

* the status of one response (the kernel's integrator, and the numpy batch
  integrator ``integrate_batch`` (``tests/batch_integrator.py``) that the
  tests cross-check it with): :data:`BATCH_STATUS` and its codes;
* the class of a cell of a map (:mod:`spiralctl.recovery`, the kernel's
  search): :data:`CLASSES` and its codes;
* the columns of the kernel's summary of one response (``RES_*``, a row of
  :data:`N_RES` numbers) and of its classified cell (``OUT_*``, a row of
  :data:`N_OUT`: the classes by each criterion, then one block of
  :data:`VERDICT_FIELDS` per criterion, at :func:`verdict_column`).

The kernel reads these module constants as compile-time constants.
"""

from __future__ import annotations

__all__ = [
    "BATCH_STATUS", "RUNNING", "COMPLETED", "STALLED", "FAILED", "DECIDED",
    "CLASSES", "RECOVERED", "NOT_RECOVERED", "STALL_LIMITED", "TRIM_INFEASIBLE",
    "NUMERICAL_FAULT", "OVERSPEED", "OVERSTRESS", "NON_RECOVERY",
    "N_RES", "N_OUT", "VERDICT_FIELDS", "verdict_column",
]

#: The status of one response: still running (never left so), reached the
#: horizon, stopped at the stall, failed numerically, or stopped once its
#: verdicts were decided (``recovered`` in the tables).
BATCH_STATUS = ("running", "completed", "stalled", "failed", "recovered")
RUNNING, COMPLETED, STALLED, FAILED, DECIDED = range(5)

#: The class of a cell (the verdict of its best elevator step).
CLASSES = ("recovered", "not_recovered", "stall_limited", "trim_infeasible", "numerical_fault",
           "overspeed", "overstress")
(RECOVERED, NOT_RECOVERED, STALL_LIMITED, TRIM_INFEASIBLE, NUMERICAL_FAULT, OVERSPEED,
 OVERSTRESS) = range(7)
#: Classes that mean: the elevator alone does not recover the cell.
NON_RECOVERY = ("not_recovered", "stall_limited", "overspeed", "overstress")

#: Columns of the summary of one response (the kernel's integrator).
(RES_STATUS, RES_T_END, RES_T_STAR, RES_SIN_GAMMA_MIN, RES_HEIGHT_AT_T_STAR, RES_HEIGHT_MIN,
 RES_ALPHA_MAX, RES_N_MAX, RES_SIN_GAMMA_AFTER, RES_SIN_GAMMA_END, RES_PHI_END, RES_STEPS,
 RES_CALLS, RES_V_MAX_TO_T_STAR, RES_N_MAX_TO_T_STAR, RES_V_MAX, RES_T_LEVEL) = range(17)
N_RES = 17

#: Columns of a classified cell: the class by Eq. (21) and by the sustained
#: criterion, the stall-limit step, a fault flag, the right-hand-side calls.
OUT_CLASS_EQ21, OUT_CLASS_SUSTAINED, OUT_STALL_STEP, OUT_FAULT, OUT_CALLS = range(5)
#: Then one block per criterion (Eq. 21, sustained) of these fields: the
#: recovering step (or the stall-limit step), t*, gamma min, the height lost to
#: t* and over the run, peak alpha, peak load factor, peak speed.
VERDICT_FIELDS = ("step", "t_recovery", "gamma_min", "height_lost", "height_lost_total",
                  "alpha_max", "load_factor_max", "V_max")
(V_STEP, V_T_STAR, V_GAMMA_MIN, V_HEIGHT, V_HEIGHT_TOTAL, V_ALPHA_MAX, V_N_MAX,
 V_V_MAX) = range(8)
OUT_VERDICT = 5
VERDICT_WIDTH = len(VERDICT_FIELDS)
N_OUT = OUT_VERDICT + 2 * VERDICT_WIDTH


def verdict_column(criterion: int, field: int = V_STEP) -> int:
    """The column of `field` (a ``V_*`` code) of criterion `criterion`
    (0 Eq. 21, 1 sustained) in a classified cell's row."""
    return OUT_VERDICT + VERDICT_WIDTH * criterion + field
