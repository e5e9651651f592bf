"""The command line: real output, help, and one-line errors with exit code 2."""

import csv
import json
import math

import pytest

from forked import run_forked
from spiralctl.cli import COMMANDS, build_parser, main


def run(*args):
    """(exit code, stdout, stderr) of the command line, in a forked child (tests/forked.py)."""
    return run_forked(list(args))


def test_trim_table_and_json(capsys):
    assert main(["trim", "--V", "35", "--phi", "40", "--gamma", "-11.5"]) == 0
    out = capsys.readouterr().out
    assert "alpha" in out and "deg" in out and "Cs" in out
    assert main(["trim", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["phi_deg"] == 40 and d["residual"] < 1e-10 and d["alpha_deg"] < 15


def test_simulate_writes_csv_and_plot(tmp_path, capsys):
    c, p = tmp_path / "r.csv", tmp_path / "r.png"
    assert main(["simulate", "--V", "35", "--phi", "40", "--gamma", "-11.5", "--de", "-5",
                 "--T", "20", "--csv", str(c), "--plot", str(p)]) == 0
    out = capsys.readouterr().out
    assert "NOT RECOVERED" in out
    rows = list(csv.DictReader(c.open()))
    assert float(rows[0]["phi_deg"]) == pytest.approx(40, abs=1e-9)
    assert float(rows[-1]["t"]) == pytest.approx(20)
    assert p.stat().st_size > 10000 and p.read_bytes()[:4] == b"\x89PNG"
    assert main(["simulate", "--gamma", "-0.5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["recovered"] is True and d["t_recovery_s"] > 0


@pytest.mark.parametrize("cmd", [[]] + [[c] for c in COMMANDS])
def test_help_is_complete(cmd, capsys):
    with pytest.raises(SystemExit) as e:
        main(cmd + ["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: spiralctl")
    assert "%%" not in out and "%(" not in out  # argparse's escapes all resolved
    parser = build_parser()
    if cmd:
        parser = parser._subparsers._group_actions[0].choices[cmd[0]]
    assert parser.description
    for action in parser._actions:  # every option and command is described
        assert action.help, action.option_strings or action.dest
        for opt in action.option_strings:
            assert opt in out


def _broken_file(tmp_path, old, new):
    from spiralctl.aircraft.aircraft_file import default_aircraft_path

    f = tmp_path / "a.toml"
    f.write_text(default_aircraft_path().read_text().replace(old, new))
    return str(f)


@pytest.mark.parametrize("args,pattern", [
    (["trim", "--V", "-3"], "speed V must be > 0"),
    (["trim", "--phi", "95"], "bank phi must be within"),
    (["trim", "--gamma", "-95"], "gamma must be within"),
    (["trim", "--V", "26", "--phi", "60"], "below the stall speed"),
    (["trim", "--V", "35", "--phi", "60"], "alpha_stall"),
    (["trim", "--V", "nan"], "finite"),
    (["trim", "--aircraft", "/no/such/file.toml"], "not found"),
    (["simulate", "--T", "0"], "--T: must be at least 0.1 s"),
    (["simulate", "--de", "-60"], "beyond its travel"),
    (["simulate", "--csv", "/no/such/dir/x.csv"], "does not exist"),
    (["nosuchcommand"], "invalid choice"),
    (["trim", "--bogus"], "unrecognized arguments"),
])
def test_bad_input_one_line_exit_2(args, pattern):
    code, out, err = run(*args)
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("spiralctl: error:"), err
    assert pattern in lines[0]


@pytest.mark.parametrize("old,new,pattern", [
    ('cbar = "1.5 m"\n', "", "geometry.cbar: missing key"),
    ("Cnb = 0.065", "Cnb = 0.065\nCnbb = 1", "aero.Cnbb: unknown key"),
    ('alpha_stall = "15 deg"', "alpha_stall = 15", "a bare number is read as radians"),
    ('Iy = "165.9 kgf*m*s**2"', 'Iy = "-165.9 kgf*m*s**2"', "mass.Iy: must be > 0"),
])
def test_broken_aircraft_file(tmp_path, old, new, pattern):
    f = _broken_file(tmp_path, old, new)
    code, out, err = run("trim", "--aircraft", f)
    assert code == 2 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and pattern in err and f in err


def test_user_aircraft_file_is_used(tmp_path):
    f = _broken_file(tmp_path, "Cnb = 0.065", "Cnb = 0.09")
    code, out, _ = run("trim", "--json", "--aircraft", f)
    d = json.loads(out)
    assert code == 0 and d["Cs"] == pytest.approx(-0.109 * -0.081 - 0.09 * (
        0.1 + 1.2 * math.radians(d["alpha_deg"])), rel=1e-9)


def test_a_warning_shows_once_per_command(capsys, monkeypatch):
    """The same warning raised again (after a filter change, which resets the
    warnings module's own record) is one line; another message is its own."""
    import warnings

    from spiralctl import cli

    def run(args):
        for _ in range(3):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
            warnings.warn("same words\nsecond line", UserWarning)
        warnings.warn("other words", UserWarning)
        return 0

    monkeypatch.setitem(cli.COMMANDS, "trim", (cli.COMMANDS["trim"][0], run))
    assert main(["trim"]) == 0
    err = capsys.readouterr().err
    assert err.count("spiralctl: warning: same words") == 1
    assert "spiralctl: warning: other words\n" in err and err.count("\n") == 2  # escaped
