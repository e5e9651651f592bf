"""The catalogue of bad input: each row is run by tests/test_catalogue.py and
printed, with the message the program really gives, in the docs
(docs/errors.rst). Add a row here and both follow.

Each row: (what, argv, file_edit, expected substring of the message).
``file_edit`` is None or (old, new): the shipped aircraft file with ``old``
replaced by ``new`` is written to ``{file}`` and passed as ``--aircraft``.
Every row must exit with code 2 and print one line on stderr.
"""

BIG = "10 MB file"

ROWS = [
    # -- conditions ---------------------------------------------------------
    ("zero speed", ["trim", "--V", "0"], None, "speed V must be > 0 m/s"),
    ("negative speed", ["trim", "--V", "-3"], None, "speed V must be > 0 m/s"),
    ("NaN speed", ["trim", "--V", "nan"], None, "argument --V: must be a finite number"),
    ("infinite speed", ["trim", "--V", "inf"], None, "argument --V: must be a finite number"),
    ("supersonic speed", ["trim", "--V", "400"], None, "speed V must be below 340 m/s"),
    ("bank of 95 deg", ["trim", "--phi", "95"], None, "bank phi must be within (-90, 90) deg"),
    ("bank of -90 deg", ["trim", "--phi", "-90"], None, "bank phi must be within (-90, 90) deg"),
    ("NaN bank", ["trim", "--phi", "nan"], None, "argument --phi: must be a finite number"),
    ("glide angle -95 deg", ["trim", "--gamma", "-95"], None,
     "flight-path angle gamma must be within (-90, 90) deg"),
    ("infinite glide angle", ["trim", "--gamma=-inf"], None,
     "argument --gamma: must be a finite number"),
    ("not a number", ["trim", "--phi", "forty"], None, "argument --phi: not a number: 'forty'"),
    ("trim that stalls", ["trim", "--V", "26", "--phi", "60"], None,
     "no gliding turn below the stall"),
    ("trim that stalls in the turn", ["trim", "--V", "35", "--phi", "60"], None,
     "at or above alpha_stall = 15 deg"),
    ("no trim (past the fold)", ["trim", "--V", "35", "--phi", "40", "--gamma", "89"], None,
     "no gliding turn found"),
    ("NaN elevator step", ["simulate", "--de", "nan"], None,
     "argument --de: must be a finite number"),
    ("step beyond travel", ["simulate", "--de", "-30"], None, "beyond its travel"),
    ("zero horizon", ["simulate", "--T", "0"], None, "argument --T: must be > 0"),
    ("negative horizon", ["simulate", "--T", "-5"], None, "argument --T: must be > 0"),
    ("infinite horizon", ["simulate", "--T", "inf"], None, "argument --T: must be a finite"),
    ("unwritable output", ["simulate", "--csv", "/proc/no/such.csv"], None,
     "does not exist"),
    ("eig: bank of 95 deg", ["eig", "--phi", "95"], None, "bank phi must be within"),
    ("eig: trim that stalls", ["eig", "--V", "35", "--phi", "60"], None, "alpha_stall"),
    ("compare-linear: NaN step", ["compare-linear", "--de", "nan"], None,
     "argument --de: must be a finite number"),
    ("compare-linear: unwritable plot", ["compare-linear", "--plot", "/no/such/dir/f.png"],
     None, "does not exist"),
    ("unknown command", ["fly"], None, "invalid choice: 'fly'"),
    ("unknown option", ["trim", "--speed", "35"], None, "unrecognized arguments: --speed"),
    # -- aircraft files -------------------------------------------------------
    ("missing aircraft file", ["trim", "--aircraft", "/no/such/aircraft.toml"], None,
     "aircraft file not found"),
    ("not TOML", ["trim", "--aircraft", "{file}"], ("[aircraft]", "[aircraft"),
     "not valid TOML"),
    ("missing key", ["trim", "--aircraft", "{file}"], ('cbar = "1.5 m"\n', ""),
     "geometry.cbar: missing key"),
    ("unknown key", ["trim", "--aircraft", "{file}"], ("Cnb = 0.065", "Cnb = 0.065\nCnB = 0.1"),
     "aero.CnB: unknown key (did you mean 'Cnb'?)"),
    ("wrong type", ["trim", "--aircraft", "{file}"], ("Clb = -0.109", 'Clb = "-0.109"'),
     "aero.Clb: must be a number or a list"),
    ("bad unit", ["trim", "--aircraft", "{file}"], ('b = "11.2 m"', 'b = "11.2 meterz"'),
     "geometry.b: unknown unit 'meterz'"),
    ("dimensionally wrong unit", ["trim", "--aircraft", "{file}"],
     ('S = "16.25 m**2"', 'S = "16.25 kg"'),
     "geometry.S: unit 'kg' is [mass], expected [length]**2"),
    ("unit-less angle (ambiguous)", ["trim", "--aircraft", "{file}"],
     ('alpha_stall = "15 deg"', "alpha_stall = 15"), "a bare number is read as radians"),
    ("NaN value", ["trim", "--aircraft", "{file}"], ("Cma = -1.97", "Cma = nan"),
     "aero.Cma: must be finite"),
    ("negative inertia", ["trim", "--aircraft", "{file}"],
     ('Ix = "121.4 kgf*m*s**2"', 'Ix = "-121.4 kgf*m*s**2"'), "mass.Ix: must be > 0"),
    ("zero mass", ["trim", "--aircraft", "{file}"], ('m = "1000 kg"', 'm = "0 kg"'),
     "mass.m: must be > 0"),
    ("stall angle out of range", ["trim", "--aircraft", "{file}"],
     ('alpha_stall = "15 deg"', 'alpha_stall = "120 deg"'), "limits.alpha_stall: must be in"),
    ("polynomial too long", ["trim", "--aircraft", "{file}"],
     ("Clr = [0.1, 1.2]", "Clr = [0.1, 1.2, 0, 0, 0.1]"), "aero.Clr: polynomial of 5"),
    ("empty polynomial", ["trim", "--aircraft", "{file}"], ("Clr = [0.1, 1.2]", "Clr = []"),
     "aero.Clr: empty list"),
    ("text that looks like code", ["trim", "--aircraft", "{file}"],
     ('m = "1000 kg"', 'm = "__import__(\'os\').getcwd()"'), "mass.m: cannot read"),
    ("file of 10 MB", ["trim", "--aircraft", "{file}"], BIG,
     "larger than the 1048576 bytes"),
]

#: Inputs that are accepted with a warning on stderr (exit code 0).
WARNINGS = [
    ("statically unstable in pitch (Cma >= 0)", ["trim", "--aircraft", "{file}"],
     ("Cma = -1.97", "Cma = 0.2"), "statically unstable in pitch"),
]
