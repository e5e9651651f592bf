"""The paper reproduced.

- :mod:`.reproduce` every figure of the paper into one folder, with its index
"""
