"""The flight model: the sympy derivation, the code generated from it, the trim.

- :mod:`.symbolic`  the one sympy model, Eqs. (1)-(10); writes the generated modules
- :mod:`.generated`, :mod:`.generated_free`, :mod:`.generated_scalar`,
  :mod:`.generated_scalar_free` the generated code (numpy, and scalar for the kernel)
- :mod:`.numeric`   the numeric model made from the generated code
- :mod:`.flight`    the two flight models: constant speed (the paper's), speed free
- :mod:`.trim`      the equilibrium gliding turn
"""
