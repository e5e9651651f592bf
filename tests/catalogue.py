"""The catalogue of bad input: each row is run by tests/test_catalogue.py and
printed, with the message the program really gives, in the docs
(docs/errors.rst). Add a row here and both follow.

Each row: (what, argv, file_edit, expected substring of the message).
``file_edit`` is None, (old, new): the shipped aircraft file with ``old``
replaced by ``new`` is written to ``{file}`` and passed as ``--aircraft``,
or one of the special files below (:func:`prepare` makes them). ``{tmp}`` in
argv is a fresh temporary directory. Every row must exit with code 2 and
print one line on stderr, within the test's time and memory limits.
"""

import os
from pathlib import Path

BIG = "10 MB file"
FIFO = "a FIFO"
DEVICE_LINK = "a symbolic link to /dev/zero"
PNG_DIR = "a directory named out.png"
HUGE_INT = "an integer of 5000 digits"

#: What the special files are, for the docs.
SPECIAL = {BIG: "the shipped file padded to 10 MB", FIFO: "FILE is a FIFO (named pipe)",
           DEVICE_LINK: "FILE is a symbolic link to /dev/zero",
           PNG_DIR: "DIR/out.png is a directory",
           HUGE_INT: "the mass written as an integer of 5000 digits"}


def prepare(edit, tmp):
    """Make the input of a row in directory `tmp`; the path that replaces ``{file}``."""
    from spiralctl.aircraft.aircraft_file import default_aircraft_path

    tmp = Path(tmp)
    f = tmp / "aircraft.toml"
    base = default_aircraft_path().read_text()
    if edit is None:
        return f
    if edit == BIG:
        f.write_text(base + "#" + "x" * (10 << 20) + "\n")
    elif edit == FIFO:
        f = tmp / "aircraft.fifo"
        os.mkfifo(f)
    elif edit == DEVICE_LINK:
        f = tmp / "aircraft-link.toml"
        os.symlink("/dev/zero", f)
    elif edit == PNG_DIR:
        (tmp / "out.png").mkdir()
    elif edit == HUGE_INT:
        f.write_text(base.replace('m = "1000 kg"', "m = 1" + "0" * 4999, 1))
    else:
        assert edit[0] in base, edit
        f.write_text(base.replace(edit[0], edit[1], 1))
    return f


def describe(edit):
    """The row's file edit, for the docs (None: no file)."""
    if edit is None:
        return None
    if isinstance(edit, str):
        return SPECIAL[edit]
    lit = [e.strip().replace("\n", " / ").replace("`", "'") or "(nothing)" for e in edit]
    return f"``{lit[0]}`` becomes ``{lit[1]}``"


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
    ("no trim (past the fold)", ["trim", "--V", "35", "--phi", "40", "--gamma", "-89"], None,
     "no gliding turn found"),
    ("NaN elevator step", ["simulate", "--de", "nan"], None,
     "argument --de: must be a finite number"),
    ("step beyond travel", ["simulate", "--de", "-30"], None, "beyond its travel"),
    ("zero horizon", ["simulate", "--T", "0"], None, "argument --T: must be at least 0.1 s"),
    ("negative horizon", ["simulate", "--T", "-5"], None, "argument --T: must be at least"),
    ("horizon shorter than one output interval", ["simulate", "--T", "0.01"], None,
     "argument --T: must be at least 0.1 s (spiralctl.validate.T_MIN)"),
    ("map: horizon of 1 ns", ["map", "--T", "1e-9"], None,
     "argument --T: must be at least 0.1 s (spiralctl.validate.T_MIN)"),
    ("infinite horizon", ["simulate", "--T", "inf"], None, "argument --T: must be a finite"),
    ("unwritable output", ["simulate", "--csv", "/proc/no/such.csv"], None,
     "does not exist"),
    ("eig: bank of 95 deg", ["eig", "--phi", "95"], None, "bank phi must be within"),
    ("eig: trim that stalls", ["eig", "--V", "35", "--phi", "60"], None, "alpha_stall"),
    ("compare-linear: NaN step", ["compare-linear", "--de", "nan"], None,
     "argument --de: must be a finite number"),
    ("compare-linear: unwritable plot", ["compare-linear", "--plot", "/no/such/dir/f.png"],
     None, "does not exist"),
    ("map: reversed range", ["map", "--phi", "70:0:1", "--gamma", "-5:0:1"], None,
     "reversed"),
    ("map: step of 0", ["map", "--phi", "0:70:0", "--gamma", "-5:0:1"], None, "step"),
    ("map: not a range", ["map", "--phi", "0:70", "--gamma", "-5:0:1"], None, "--phi"),
    ("map: too many cells", ["map", "--phi", "0:70:0.01", "--gamma", "-25:0:0.01"], None,
     "raise it with --limit cells=17509501"),
    ("map: empty --plot", ["map", "--plot="], None, "argument --plot: an empty path"),
    ("map: unwritable --out", ["map", "--phi", "0:10:5", "--gamma", "-5:0:5", "--out",
                               "/no/such/dir/m.csv"], None, "does not exist"),
    ("recover: bank of 95 deg", ["recover", "--phi", "95"], None, "bank phi must be within"),
    ("recover: zero horizon", ["recover", "--T", "0"], None, "argument --T: must be at least"),
    ("reproduce: --out is a file", ["reproduce", "--out", "/etc/hostname"], None, "--out"),
    ("import-jsbsim: reversed alpha range", ["import-jsbsim", "c172p", "--out", "/tmp/x.toml",
                                             "--alpha", "10:5"], None,
     "argument --alpha: alpha range needs LOW < HIGH"),
    ("import-jsbsim: unwritable --out", ["import-jsbsim", "c172p", "--out",
                                         "/no/such/dir/c.toml"], None, "does not exist"),
    ("import-jsbsim: point mass without a weight", ["import-jsbsim", "c172p", "--out",
                                                    "/tmp/x.toml", "--load", "Pilot"], None,
     "argument --load: expected NAME=KG"),
    ("crosscheck: bank of 95 deg", ["crosscheck", "--jsbsim", "c172p", "--phi", "95"], None,
     "bank phi must be within"),
    ("unknown command", ["fly"], None, "invalid choice: 'fly'"),
    ("unknown option", ["trim", "--speed", "35"], None,
     "unrecognized arguments: --speed 35 (did you mean --V?)"),
    # -- sweep ------------------------------------------------------------------
    ("sweep: unknown derivative", ["sweep", "--vary", "Cxx=0:1:0.5", "--out", "/tmp/x"], None,
     "--vary: unknown derivative 'Cxx'"),
    ("sweep: reversed range", ["sweep", "--vary", "Cnb=0.09:0.04:0.005", "--out", "/tmp/x"],
     None, "range 0.09:0.04:0.005 is reversed"),
    ("sweep: --vary without a range", ["sweep", "--vary", "Cnb", "--out", "/tmp/x"], None,
     "argument --vary: expected NAME=START:STOP:STEP"),
    ("sweep: perturbation of 100 %", ["sweep", "--monte-carlo", "5", "--perturb", "1",
                                      "--out", "/tmp/x"], None, "--perturb must be in [0, 1)"),
    ("sweep: no Monte Carlo draw", ["sweep", "--monte-carlo", "0", "--out", "/tmp/x"], None,
     "--monte-carlo must be an integer >= 1"),
    ("sweep: --perturb without --monte-carlo", ["sweep", "--perturb", "0.1", "--out", "/tmp/x"],
     None, "--perturb and --seed need --monte-carlo"),
    ("sweep: zero workers", ["sweep", "--workers", "0", "--out", "/tmp/x"], None,
     "argument --workers: must be >= 1"),
    ("sweep: --out not empty, no sweep in it", ["sweep", "--out", "/etc"], None,
     "--out /etc: directory is not empty and holds no sweep"),
    ("sweep: scheduler address without scheme", ["sweep", "--scheduler", "localhost:8786",
                                                 "--out", "/tmp/x"], None,
     "expected an address like tcp://HOST:PORT"),
    ("sweep: unreachable scheduler", ["sweep", "--scheduler", "tcp://127.0.0.1:9",
                                      "--scheduler-timeout", "0.3", "--out", "/tmp/x"], None,
     "--scheduler tcp://127.0.0.1:9: cannot connect"),
    ("map: unreachable scheduler", ["map", "--scheduler", "tcp://127.0.0.1:9",
                                    "--scheduler-timeout", "0.3"], None,
     "--scheduler tcp://127.0.0.1:9: cannot connect"),
    ("map: --metric without --plot", ["map", "--metric", "height_lost"], None,
     "map --metric chooses what the plot draws: give --plot FILE.png too"),
    ("map: --metric with --law", ["map", "--metric", "t_recovery", "--law", "--plot",
                                  "/tmp/x.png"], None, "map --metric is not drawn with --law"),
    ("map: --workers with --scheduler", ["map", "--workers", "2", "--scheduler",
                                         "tcp://127.0.0.1:9"], None,
     "argument --scheduler: not allowed with argument --workers"),
    ("map: a speed given twice", ["map", "--V", "35", "--V", "35.0"], None,
     "map: --V 35 is given twice"),
    ("sweep: a speed given twice", ["sweep", "--V", "30", "--V", "40", "--V", "30", "--out",
                                    "/tmp/x"], None, "sweep: --V 30 is given twice"),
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
    ("stability axes with a derivative in alpha", ["trim", "--aircraft", "{file}"],
     ("CL0 = 0.2", 'axes = "stability"\naxes_alpha = "2 deg"\nCL0 = 0.2'),
     "aero.Clr: a polynomial in alpha cannot be given in stability axes"),
    ("stability axes without their alpha", ["trim", "--aircraft", "{file}"],
     ("CL0 = 0.2", 'axes = "stability"\nCL0 = 0.2'), "aero.axes_alpha: missing key"),
    ("polynomial too long", ["trim", "--aircraft", "{file}"],
     ("Clr = [0.1, 1.2]", "Clr = [0.1, 1.2, 0, 0, 0.1]"), "aero.Clr: polynomial of 5"),
    ("empty polynomial", ["trim", "--aircraft", "{file}"], ("Clr = [0.1, 1.2]", "Clr = []"),
     "aero.Clr: empty list"),
    ("text that looks like code", ["trim", "--aircraft", "{file}"],
     ('m = "1000 kg"', 'm = "__import__(\'os\').getcwd()"'), "mass.m: cannot read"),
    ("file of 10 MB", ["trim", "--aircraft", "{file}"], BIG,
     "larger than the 1048576 bytes"),
]

# -- hardening: each class of attack --------------------------------------------
ROWS += [
    # 1. hangs and exhausted memory from small inputs: sizes checked before work
    ("exponent tower in a unit", ["trim", "--aircraft", "{file}"],
     ('m = "1000 kg"', 'm = "1000 kg**9**9**9"'), "mass.m: unit 'kg**9**9**9': exponent"),
    ("unit of 200 characters", ["trim", "--aircraft", "{file}"],
     ('b = "11.2 m"', 'b = "11.2 ' + "m*" * 99 + 'm"'), "geometry.b: value of"),
    ("unit with many factors", ["trim", "--aircraft", "{file}"],
     ('b = "11.2 m"', 'b = "11.2 ' + "m/m*" * 8 + 'm"'), "more than 12 factors"),
    ("aircraft file is a FIFO", ["trim", "--aircraft", "{file}"], FIFO,
     "is a FIFO, not a regular file"),
    ("aircraft file links to a device", ["trim", "--aircraft", "{file}"], DEVICE_LINK,
     "is a device, not a regular file"),
    ("aircraft file is a directory", ["trim", "--aircraft", "{tmp}"], None,
     "is a directory, not an aircraft file"),
    ("map: range of 7e10 points", ["map", "--phi", "0:70:1e-9"], None,
     "range 0:70:1e-09 has too many points: 7e+10 is more than the limit of 1e+06"),
    ("map: --force past the range limit", ["map", "--phi", "0:70:1e-9", "--force"], None,
     "--limit grid_points=N"),
    ("sweep: family of 1e9 members", ["sweep", "--vary", "Cnb=0:1:1e-9", "--out", "{tmp}/s"],
     None, "range 0:1:1e-09 has too many points"),
    ("sweep: 1e9 Monte Carlo draws", ["sweep", "--monte-carlo", "1000000000", "--out",
                                      "{tmp}/s"], None,
     "sweep variants: 1000000000 is more than the limit of 10000"),
    ("sweep: too many cells", ["sweep", "--monte-carlo", "1000", "--out", "{tmp}/s"], None,
     "sweep of 1000 variant(s) x 3621 cells: 3621000 is more than the limit"),
    ("sweep: too many chunks", ["sweep", "--monte-carlo", "100", "--chunk-size", "1", "--out",
                                "{tmp}/s"], None, "chunks: 362100 is more than the limit"),
    ("trim: post-pull elevator beyond its travel", ["trim", "--de", "100"], None,
     "elevator step 100 deg puts the elevator at 89.45 deg, beyond its travel [-28, 23] deg"),
    ("trim: post-pull step of 1e308 deg", ["trim", "--de", "1e308"], None,
     "puts the elevator at 1e+308 deg, beyond its travel"),
    ("hq: grid of 42021 cells", ["hq", "--V", "20:150:0.5", "--phi", "0:80:0.5"], None,
     "hq grid (V x phi0) has too many cells: 42021 is more than the limit of 2000"),
    ("map: horizon of 1e6 s", ["map", "--phi", "40", "--gamma", "-11.5", "--T", "1e6", "--out",
                               "{tmp}/m.csv"], None, "horizon T = 1e+06 s"),
    ("simulate: horizon of 1e9 s", ["simulate", "--T", "1e9"], None,
     "horizon T = 1e+09 s is more than the limit of 600 s"),
    ("simulate: horizon of 1e6 s", ["simulate", "--T", "1e6"], None,
     "--limit horizon=N"),
    ("compare-linear: horizon of 1e6 s", ["compare-linear", "--T", "1e6"], None,
     "horizon T = 1e+06 s"),
    ("recover: horizon of 1e6 s", ["recover", "--T", "1e6"], None, "horizon T = 1e+06 s"),
    ("raised horizon, too many samples", ["simulate", "--T", "1e5", "--limit", "horizon=1e6"],
     None, "gives too many output samples"),
    ("unknown limit", ["trim", "--limit", "speed=3"], None, "unknown limit 'speed'"),
    ("limit that is not a number", ["trim", "--limit", "cells=lots"], None,
     "argument --limit: not a number"),
    # 3. tracebacks where one line is promised
    ("CSV on a full device", ["simulate", "--T", "1", "--csv", "/dev/full"], None,
     "--csv /dev/full: cannot write (No space left on device, ENOSPC)"),
    ("map CSV on a full device", ["map", "--phi", "10", "--gamma", "-5", "--T", "2", "--out",
                                  "/dev/full", "--no-progress"], None,
     "--out /dev/full: cannot write (No space left on device, ENOSPC)"),
    ("plot in an unknown format", ["simulate", "--T", "1", "--plot", "{tmp}/x.xyz"], None,
     "unsupported figure format 'xyz'"),
    ("plot whose .png is a directory", ["simulate", "--T", "1", "--plot", "{tmp}/out"],
     PNG_DIR, "out.png: is a directory"),
    ("plot onto a directory", ["simulate", "--T", "1", "--plot", "{tmp}"], None,
     "is a directory"),
    ("integer of 500 digits", ["trim", "--aircraft", "{file}"],
     ('m = "1000 kg"', "m = 1" + "0" * 500), "mass.m: must be a finite number of reasonable "
                                            "size, got an integer of 501 digits"),
    ("integer of 5000 digits", ["trim", "--aircraft", "{file}"], HUGE_INT,
     "not valid TOML (Exceeds the limit (4300 digits)"),
    ("huge integer derivative", ["trim", "--aircraft", "{file}"],
     ("Clb = -0.109", "Clb = -1" + "0" * 400), "aero.Clb: must be a finite number of "
                                               "reasonable size"),
    ("offset unit (degC/s) for g", ["trim", "--aircraft", "{file}"],
     ('g = "9.81 m/s**2"', 'g = "9.81 degC/s"'), "environment.g: unit 'degC/s' is"),
    ("offset unit (degF) for a mass", ["trim", "--aircraft", "{file}"],
     ('m = "1000 kg"', 'm = "1000 degF"'), "mass.m: unit 'degF' is"),
    ("offset unit in a product", ["trim", "--aircraft", "{file}"],
     ('Ix = "121.4 kgf*m*s**2"', 'Ix = "121.4 degC*kg*m"'), "mass.Ix: unit 'degC*kg*m'"),
    ("a family with a negative lift slope", ["sweep", "--vary", "CLa=-1:1:1", "--out",
                                             "{tmp}/s"], None,
     "variant CLa=-1: aero.CLa: the lift slope must be > 0"),
    ("negative Monte Carlo seed", ["sweep", "--monte-carlo", "2", "--seed", "-1", "--out",
                                   "{tmp}/s"], None, "--seed must be an integer >= 0"),
    ("a million local workers", ["sweep", "--workers", "1000000", "--out", "{tmp}/s"], None,
     "--workers: processes: 1000000 is more than the limit of 256"),
    ("scheduler timeout of 1e300 s", ["sweep", "--scheduler", "tcp://127.0.0.1:9",
                                      "--scheduler-timeout", "1e300", "--out", "{tmp}/s"],
     None, "--scheduler-timeout must be in (0, 600] s"),
    ("scheduler of another scheme", ["sweep", "--scheduler", "udp://127.0.0.1:8786", "--out",
                                     "{tmp}/s"], None, "only tcp:// addresses are supported"),
    # 4. silent wrong numbers
    ("spurious trim root (climbing, n < 0)", ["trim", "--V", "150", "--phi", "80", "--gamma",
                                              "80"], None, "needs thrust"),
    ("climbing turn", ["trim", "--gamma", "5"], None,
     "a steady climbing turn (gamma > 0) needs thrust: spiralctl trims gliding turns only"),
    ("climbing turn: eig", ["eig", "--gamma", "0.1"], None, "needs thrust"),
    ("spurious root turning against the bank", ["trim", "--V", "20", "--phi", "-24.72",
                                                "--gamma", "-89"], None,
     "the solution turns against the bank"),
    ("mass of one gram", ["trim", "--aircraft", "{file}"], ('m = "1000 kg"', 'm = "1 g"'),
     "mass.m: 0.001 kg is implausible for an aircraft"),
    ("lift slope of 1e300", ["trim", "--aircraft", "{file}"], ("CLa = 5.1", "CLa = 1e300"),
     "aero.CLa: coefficient 1e+300 is implausible"),
    ("negative lift slope", ["trim", "--aircraft", "{file}"], ("CLa = 5.1", "CLa = -5.1"),
     "aero.CLa: the lift slope must be > 0 below the stall"),
    ("inertias against the triangle inequality", ["trim", "--aircraft", "{file}"],
     ('Iz = "253.5 kgf*m*s**2"', 'Iz = "600 kgf*m*s**2"'),
     "mass.Iz: Ix + Iy = 2817.45 < Iz = 5883.99 kg m^2: no rigid body"),
    ("radius of gyration of 1 km", ["trim", "--aircraft", "{file}"],
     ('Ix = "121.4 kgf*m*s**2"', 'Ix = "1e9 kg*m**2"'), "mass.Ix: 1e+09 kg m^2 is "
                                                       "implausible"),
    ("density of water", ["trim", "--aircraft", "{file}"],
     ('rho = "1.225 kg/m**3"', 'rho = "1.225 g/cm**3"'), "environment.rho: 1225 kg/m^3 is "
                                                         "implausible"),
    ("angle in percent", ["trim", "--aircraft", "{file}"],
     ('alpha_stall = "15 deg"', 'alpha_stall = "26 percent"'),
     "limits.alpha_stall: unit 'percent' not an angle unit"),
    ("surface rate in hertz", ["trim", "--aircraft", "{file}"],
     ('surface_rate_max = "60 deg/s"', 'surface_rate_max = "1 Hz"'),
     "a hertz is a cycle per second"),
    ("inertia with a stray angle", ["trim", "--aircraft", "{file}"],
     ('Ix = "121.4 kgf*m*s**2"', 'Ix = "121.4 kgf*m*s**2*rad"'),
     "holds a dimensionless unit"),
    # 5. text that forges output: echoed escaped, one line
    ("key with a newline", ["trim", "--aircraft", "{file}"],
     ("Cnb = 0.065", 'Cnb = 0.065\n"Cn\\nspiralctl: error: forged" = 1'),
     "aero.Cn\\nspiralctl: error: forged: unknown key"),
    ("table name with a terminal escape", ["trim", "--aircraft", "{file}"],
     ("[notes]", '["no\\u001b[31mtes"]'), "[no\\x1b[31mtes]: unknown table"),
    ("path with a newline", ["trim", "--aircraft", "/no/such\nspiralctl: error: forged"], None,
     "/no/such\\nspiralctl: error: forged: aircraft file not found"),
    ("plot path with an escape", ["simulate", "--plot", "{tmp}/x.\x1b[2J"], None,
     "\\x1b[2J"),
    ("derivative list with a string", ["trim", "--aircraft", "{file}"],
     ("Clr = [0.1, 1.2]", 'Clr = [0.1, "\\u001b[31m"]'), "aero.Clr: coefficient '\\x1b[31m'"),
]

#: Inputs that are accepted with a warning on stderr (exit code 0).
WARNINGS = [
    ("statically unstable in pitch (Cma >= 0)", ["trim", "--aircraft", "{file}"],
     ("Cma = -1.97", "Cma = 0.2"), "statically unstable in pitch"),
]
