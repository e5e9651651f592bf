"""The aircraft: its data, read from a TOML file, and the published aircraft.

- :mod:`.aircraft_file` the Aircraft, the file's parsing and units, the physical checks
- :mod:`.cache`         a verified cache of parsed aircraft files (fast start)
- :mod:`.published`     the aircraft of published studies, with their stated results
"""
