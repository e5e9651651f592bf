"""Recovery by control law and by a pilot.

- :mod:`.law`          the designed roll-levelling recovery law, its maps, reaction time
- :mod:`.case`         one recovery case: the law beside the elevator step (``recover``)
- :mod:`.pilot`        a human pilot's sequenced technique (level, then pull)
- :mod:`.rates`        the arithmetic of the law and of the pilot, defined once
- :mod:`.design_point` the design point both start from
"""
