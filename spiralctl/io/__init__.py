"""Files: every file written, every echoed text escaped, the one CSV writer.

- :mod:`.output`  atomic writes, the output target, escaping of echoed text
- :mod:`.csvfile` the one CSV writer of named columns (one precision)
"""
