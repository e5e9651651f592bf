"""Figures.

- :mod:`.plotting` every figure (the only module importing matplotlib)
"""
