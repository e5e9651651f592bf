"""Recovery maps: the elevator-only search over a grid of gliding turns (Figs. 6-7).

- :mod:`.recovery`  the cell table, the search, the maps
- :mod:`.kernel`    the compiled (numba) map kernel, generated from the model
  (its code in ``_kernel_jit``, what it is built from and with in ``_kernel_build``)
"""
