"""--json on every command: one JSON object of the same shape; and the one-line CLI conventions."""

import csv
import io
import json
import math
import os

import pytest

from spiralctl import cli
from spiralctl.cli import COMMANDS, main
from spiralctl.cli import common as cli_common
from spiralctl.io.csvfile import SIGNIFICANT_DIGITS, format_number
from spiralctl.reproduce import reproduce as rp

SMALL_GRID = ["--phi", "0:60:20", "--gamma", "-20:0:10", "--T", "5"]

ARGS = {
    "trim": [],
    "simulate": ["--T", "5"],
    "eig": [],
    "compare-linear": ["--T", "5"],
    "map": SMALL_GRID,
    "sweep": SMALL_GRID + ["--vary", "Cnb=0.05:0.08:0.03", "--no-progress"],
    "recover": ["--T", "5"],
    "reproduce": ["--quiet"],
    "hq": ["--V", "35", "--phi", "0"],
    "import-jsbsim": ["c172p"],
    "crosscheck": ["--jsbsim", "c172p", "--T", "3"],
    "fleet": ["--jsbsim", "blank", "--no-progress"],
}
#: Commands that need the optional JSBSim extra.
_JSBSIM = ("import-jsbsim", "crosscheck", "fleet")


def _json(capsys, argv):
    assert main(argv) == 0
    out = capsys.readouterr().out
    return json.loads(out)  # the whole of stdout is one JSON object


def test_every_command_is_covered():
    assert set(ARGS) == set(COMMANDS)


@pytest.mark.parametrize("command", sorted(ARGS))
def test_json_has_the_common_shape(command, tmp_path, capsys, monkeypatch):
    if command in _JSBSIM:
        pytest.importorskip("jsbsim")
    argv = [command, "--json"] + ARGS[command]
    if command == "import-jsbsim":
        argv += ["--out", str(tmp_path / "c172p.toml")]
    if command == "sweep":
        argv += ["--out", str(tmp_path / "sw")]
    if command == "reproduce":
        cheap = [p for p in rp.REGISTRY if p.name == "fig4_spiral_dive"]
        monkeypatch.setattr(rp, "REGISTRY", cheap)
        argv += ["--out", str(tmp_path / "paper")]
    d = _json(capsys, argv)
    assert d["command"] == command
    assert d["version"] == cli_common.package_version()
    assert isinstance(d["files"], dict)
    assert list(d)[:2] == ["command", "version"] and list(d)[-1] == "files"
    for path in d["files"].values():
        assert (tmp_path / path).exists() or os.path.exists(path)
    text = json.dumps(d)
    assert "NaN" not in text and "Infinity" not in text  # strict JSON
    assert not sorted(_unitless(d)), command


#: Dimensional quantities, as a key would name them without a unit.
UNITLESS = {"V", "T", "turn_radius", "t_recovery", "t_end", "t_wings_level", "V_min", "V_max",
            "V_NE", "V_final", "V_stall", "probe_V", "wn", "period", "t_half", "t_double",
            "time_constant", "real", "imag", "seconds", "rms_window", "t_depart",
            "slow_mode_wn", "eigenvalues", "eigenvalues_wings_level", "t_alpha_stall",
            "t_bank_beyond_90", "roll_tau", "spiral_t2", "dr_wn", "dr_zeta_wn", "phi", "gamma",
            "alpha", "beta", "theta", "p", "q", "r", "psi_dot", "delta_e", "delta_a", "delta_r"}


def _unitless(d, where=""):
    """Keys of UNITLESS anywhere in `d`, except as the names of states (participation
    factors), of requirements (hq's limits, each with its 'unit') and of ratios."""
    if isinstance(d, list):
        for x in d:
            yield from _unitless(x, where)
    elif isinstance(d, dict):
        for k, v in d.items():
            if k in UNITLESS:
                yield f"{where}/{k}"
            if k not in ("participation", "limits", "rms_ratio_turn_over_qe"):
                yield from _unitless(v, f"{where}/{k}")


def test_json_keys_carry_their_units(capsys):
    d = _json(capsys, ["trim", "--json", "--V", "35", "--phi", "40", "--gamma", "-11.5"])
    # the units the names say, by the kinematics: R [m] = V [m/s] cos(gamma) / psi_dot [rad/s]
    want = d["V_m_s"] * math.cos(math.radians(d["gamma_deg"])) / math.radians(d["psi_dot_deg_s"])
    assert d["V_m_s"] == 35 and d["turn_radius_m"] == pytest.approx(want, rel=1e-9)
    d = _json(capsys, ["simulate", "--json", "--T", "5"])
    assert d["T_s"] == 5 and d["t_end_s"] == pytest.approx(5)
    d = _json(capsys, ["eig", "--json"])
    for m in d["modes"]:
        if m["oscillatory"]:
            assert m["wn_rad_s"] == pytest.approx(math.hypot(m["real_1_s"], m["imag_rad_s"]))
            assert m["period_s"] == pytest.approx(2 * math.pi / m["imag_rad_s"])


def test_json_reproduce_lists_its_files(tmp_path, capsys, monkeypatch):
    cheap = [p for p in rp.REGISTRY if p.name == "fig4_spiral_dive"]
    monkeypatch.setattr(rp, "REGISTRY", cheap)
    d = _json(capsys, ["reproduce", "--json", "--quiet", "--out", str(tmp_path)])
    (prod,) = d["producers"]
    assert prod["name"] == "fig4_spiral_dive" and prod["error"] is None and prod["files"]
    assert all((tmp_path / p).is_file() or os.path.isfile(p) for p in prod["files"])
    assert d["files"]["index"].endswith("index.html")


def test_json_map_boundary_is_the_csv_boundary(tmp_path, capsys):
    out = tmp_path / "m.csv"
    d = _json(capsys, ["map", "--json", "--out", str(out)] + SMALL_GRID)
    assert d["files"] == {"csv": str(out)}
    assert d["cells"] == sum(d["counts"].values()) == 4 * 3
    rows = list(csv.DictReader(out.open()))
    (b,) = d["boundary"]
    for g, pb in zip(b["gamma0_deg"], b["phi_b_deg"]):
        bad = [abs(float(r["phi0_deg"])) for r in rows if math.isclose(float(r["gamma0_deg"]), g)
               and r["class"] in ("not_recovered", "stall_limited")]
        assert pb == (min(bad) if bad else None)


def test_json_sweep_gives_every_gamma_column(tmp_path, capsys):
    d = _json(capsys, ["sweep", "--json", "--out", str(tmp_path / "s"), "--no-progress",
                       "--phi", "0:60:30", "--gamma", "-25:0:1", "--T", "3"])
    (b,) = d["boundary"]
    assert len(b["gamma0_deg"]) == 26 and len(b["phi_b_deg"]["nominal"]) == 26


def test_sweep_text_table_shows_every_gamma_column(tmp_path, capsys):
    assert main(["sweep", "--out", str(tmp_path / "s"), "--no-progress", "--phi", "0:60:30",
                 "--gamma", "-25:0:5", "--T", "3"]) == 0
    out = capsys.readouterr().out
    header = [ln for ln in out.splitlines() if ln.strip().startswith("gamma0 [deg]")]
    shown = [float(v) for ln in header for v in ln.split()[2:]]
    assert shown == [-25, -20, -15, -10, -5, 0]


def test_csv_precision_is_one_constant():
    assert SIGNIFICANT_DIGITS == 10
    assert format_number(math.pi) == "3.141592654"
    assert format_number(float("nan")) == "nan"


def test_eig_says_why_cs_and_a_stable_pair_both_hold(capsys):
    assert main(["eig", "--phi", "40"]) == 0
    lines = capsys.readouterr().out.splitlines()
    why = [ln for ln in lines if "why both" in ln]
    assert len(why) == 1 and "wings-level" in why[0] and "stable here" in why[0]


def test_unknown_option_names_the_program_once(capsys):
    assert main(["trim", "--v", "35"]) == 2
    err = capsys.readouterr().err
    assert err == "spiralctl: error: trim: unrecognized arguments: --v 35 (did you mean --V?)\n"
    assert main(["trim", "--V", "abc"]) == 2
    assert capsys.readouterr().err.startswith("spiralctl: error: trim: argument --V")


def test_no_progress_bar_when_stderr_is_not_a_terminal(monkeypatch):
    monkeypatch.setattr("sys.stderr", io.StringIO())
    assert cli.progress_disabled(False) is True
    assert cli.progress_disabled(True) is True

    class Tty(io.StringIO):
        def isatty(self):
            return True

    monkeypatch.setattr("sys.stderr", Tty())
    assert cli.progress_disabled(False) is False
    assert cli.progress_disabled(True) is True
