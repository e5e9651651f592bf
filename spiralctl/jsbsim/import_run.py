"""One import as ``spiralctl import-jsbsim`` runs it: :func:`import_run`.

:func:`spiralctl.jsbsim.importer.import_jsbsim` with the JSBSim name it imported and the
file it wrote. The command line only renders the :class:`ImportRun` it returns:
:meth:`ImportRun.to_dict` is its ``--json``, :meth:`ImportRun.to_text` its text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["ImportRun", "import_run"]


@dataclass
class ImportRun:
    """An import with what it was asked.

    Attributes
    ----------
    jsbsim : str
        The JSBSim aircraft name.
    out : str
        The aircraft file written.
    result : ImportResult
        What :func:`spiralctl.jsbsim.importer.import_jsbsim` measured, fitted and warned.
    """

    jsbsim: str
    out: str
    result: object

    def to_dict(self) -> dict:
        """Evaluations, times, the fitted alpha range, the stall, the matched alpha and the
        warnings (degrees, seconds): the JSON of ``import-jsbsim``."""
        r = self.result
        lo, hi = (math.degrees(a) for a in r.alpha_range)
        return {"aircraft": self.jsbsim, "evaluations": r.probe.evaluations,
                "probe_time_s": r.probe.seconds, "time_s": r.seconds,
                "alpha_range_deg": [lo, hi], "alpha_stall_deg": math.degrees(r.alpha_stall),
                "match_alpha_deg": None if r.probe.match_alpha is None
                else math.degrees(r.probe.match_alpha),
                "warnings": [str(w) for w in r.warnings]}

    def to_text(self) -> str:
        """One line: the probe, the fitted range, the stall, the number of warnings (the
        file written follows it on the command line)."""
        r = self.result
        lo, hi = (math.degrees(a) for a in r.alpha_range)
        # (the probe's time, as the file's header gives it; the whole import took longer)
        return (f"JSBSim {self.jsbsim}: {r.probe.evaluations} evaluations in "
                f"{r.probe.seconds:.2f} s (import {r.seconds:.2f} s); "
                f"derivatives fitted over alpha {lo:.1f}..{hi:.1f} deg, alpha_stall "
                f"{math.degrees(r.alpha_stall):.2f} deg, {len(r.warnings)} warning(s)")


def import_run(aircraft: str, out, **options) -> ImportRun:
    """Import the JSBSim aircraft `aircraft` into the aircraft file `out`.

    Parameters
    ----------
    aircraft : str
        JSBSim aircraft name.
    out : str or Path
        Aircraft file to write.
    **options
        The keyword options of :func:`spiralctl.jsbsim.importer.import_jsbsim` (``V``,
        ``altitude``, ``flaps_deg``, ``alpha_range_deg``, ``loading``, ``new_terms``,
        ``match_alpha_deg``, ``match_turn``).

    Returns
    -------
    ImportRun
    """
    from .importer import import_jsbsim

    return ImportRun(aircraft, str(out), import_jsbsim(aircraft, out, **options))
