"""Analyses of one case: responses, linear models, modes, verdicts, handling qualities.

- :mod:`.simulate`       nonlinear responses to an elevator step
- :mod:`.criteria`       the verdicts, defined once: Eq. (21) and ``sustained``
- :mod:`.linear`         state-space models about the turn and the quasi-equilibrium
- :mod:`.modes`          named modes, Cs, time-scale separation, phases
- :mod:`.hq`             handling-qualities levels of the modes (MIL-F-8785C)
- :mod:`.compare_models` one case on both models: what constant speed costs
- :mod:`.study`          the paper's missing data bounded by its statements
"""
