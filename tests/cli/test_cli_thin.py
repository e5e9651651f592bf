"""The commands are thin: each parses, calls one public function and renders the result
object it returns (its to_dict() is the --json, its to_text() the text)."""

import ast
import json
import math
import re
import warnings
from pathlib import Path

import pytest

import spiralctl.cli as cli_pkg
from spiralctl.aircraft.aircraft_file import default_aircraft
from spiralctl.cli import main
from spiralctl.model.trim import trim

CLI = Path(cli_pkg.__file__).parent

#: command module -> the one public function it calls, "module:function".
THIN = {"map": "maps.map_run:run_map", "simulate": "analysis.reports:elevator_step",
        "eig": "analysis.reports:mode_report", "hq": "analysis.reports:hq_report",
        "crosscheck": "jsbsim.crosscheck_run:crosscheck_run",
        "recover": "law.case:recovery_case", "trim": "analysis.reports:trim_report",
        "compare_linear": "analysis.reports:linear_report",
        "sweep": "sweep.sweep_run:sweep_run", "fleet": "jsbsim.fleet:fleet",
        "import_jsbsim": "jsbsim.import_run:import_run",
        "reproduce": "reproduce.reproduce:reproduce"}

#: What a command module may import of a banned module: the names of what is installed,
#: to check a flag's values before any work.
ALLOWED = {("..jsbsim.importer", "bundled_aircraft")}


def _imports(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            yield "." * node.level + (node.module or ""), [a.name for a in node.names]
        elif isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, []


@pytest.mark.parametrize("command", sorted(THIN))
def test_the_command_module_only_parses_and_renders(command):
    path = CLI / f"{command}.py"
    mod, func = THIN[command].split(":")
    found = list(_imports(path))
    assert any(m == ".." + mod and func in names for m, names in found), found
    # no numerical work of its own: neither numpy nor the integrators, trims of cells,
    # modes or searches are imported by the command module
    banned = ("numpy", "..analysis.simulate", "..analysis.modes", "..analysis.compare_models",
              "..maps.recovery:recovery_map", "..law.law", "..jsbsim.crosscheck",
              "..jsbsim.importer", "..model.trim:steady_state", "..analysis.linear",
              "..sweep.executors", "..sweep.summary", "..sweep.store", "..sweep.variants")
    for m, names in found:
        names = [n for n in names if (m, n) not in ALLOWED]
        for b in banned:
            bm, _, bn = b.partition(":")
            assert not (m == bm and (not bn and (names or m == "numpy") or bn in names)), \
                (command, m, names)


def _same(got, want, where="json"):
    """The JSON `got` is `want` (floats to rounding: an input echoed as given may differ
    from its degrees turned into radians and back in the last digit)."""
    if isinstance(want, dict):
        assert isinstance(got, dict) and list(got) == list(want), where
        for k in want:
            _same(got[k], want[k], f"{where}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want)):
            _same(g, w, f"{where}[{i}]")
    elif isinstance(want, float):
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12), where
    else:
        assert got == want, where


def _payload(text):
    """The result keys of one --json object (without command, version, files)."""
    return {k: v for k, v in json.loads(text).items()
            if k not in ("command", "version", "files")}


def _want(result):
    from spiralctl.cli.common import jsonable

    return json.loads(json.dumps(jsonable(result)))


@pytest.mark.parametrize("argv", [[], ["--de", "-5"], ["--de", "30"],
                                  ["--model", "speed-free", "--power-off"]])
def test_trim_json_and_text_are_the_result_object(argv, capsys):
    from spiralctl.analysis.reports import trim_report
    from spiralctl.model.trim import trim_power_off

    ac = default_aircraft()
    if "--power-off" in argv:
        start = trim_power_off(ac, 35.0, math.radians(40))
    else:
        start = trim(ac, 35.0, math.radians(40), math.radians(-11.5))
    de = float(argv[1]) if "--de" in argv else None
    rep = trim_report(start, None if de is None else math.radians(de))
    # the step of 30 deg finds no post-pull equilibrium: the report says why
    assert (rep.steady is None) == (de in (None, 30.0))
    assert (rep.steady_error is not None) == (de == 30.0)
    assert main(["trim", *argv]) == 0
    assert capsys.readouterr().out == rep.to_text() + "\n"
    assert main(["trim", "--json", *argv]) == 0
    d = _payload(capsys.readouterr().out)
    _same(d, _want(rep.to_dict()))
    assert ("post_pull" in d) == (de is not None)


@pytest.mark.parametrize("phi", [40.0, 0.0])
def test_trim_text_gives_the_turn_radius(phi, capsys):
    """The radius of the turn's ground track, V cos(gamma) / psi_dot (inf wings level)."""
    t = trim(default_aircraft(), 35.0, math.radians(phi), math.radians(-11.5))
    assert main(["trim", "--phi", str(phi)]) == 0
    row = [ln.split() for ln in capsys.readouterr().out.splitlines()
           if ln.split()[:1] == ["turn_radius"]]
    assert len(row) == 1 and row[0][2] == "m"
    want = 35.0 * math.cos(t.gamma) / t.psi_dot if t.psi_dot else math.inf
    assert float(row[0][1]) == pytest.approx(want, rel=1e-5)


@pytest.mark.parametrize("model", ["constant-speed", "speed-free"])
def test_compare_linear_json_and_text_are_the_result_object(model, capsys):
    from spiralctl.analysis.reports import linear_report
    from spiralctl.model.trim import trim_speed_free

    ac = default_aircraft()
    args = (ac, 35.0, math.radians(40), math.radians(-11.5))
    start = trim(*args) if model == "constant-speed" else trim_speed_free(*args)
    rep = linear_report(start, math.radians(-5), 4.0, model=model)
    argv = ["compare-linear", "--T", "4", "--model", model]
    assert main(argv) == 0
    assert capsys.readouterr().out == rep.to_text() + "\n"
    assert main(argv + ["--json"]) == 0
    d = _payload(capsys.readouterr().out)
    _same(d, _want(rep.to_dict()))
    assert d["rms_error"]["turn"]["gamma_deg"] > 0 and d["aircraft"] == ac.name


def test_sweep_json_and_text_are_the_result_object(tmp_path, capsys):
    from spiralctl.sweep.sweep_run import sweep_run

    argv = ["--phi", "0:60:30", "--gamma", "-20:0:10", "--T", "3", "--vary",
            "Cnb=0.05:0.08:0.03", "--vary", "Clp=-0.5", "--no-progress"]
    rep = sweep_run(default_aircraft(), [35.0], (0.0, 60.0, 30.0), (-20.0, 0.0, 10.0),
                    tmp_path / "lib", T=3.0,
                    vary=[("Cnb", (0.05, 0.08, 0.03)), ("Clp", (-0.5, -0.5, 1.0))])

    def same_text(text, out):  # but for the wall time and the folder
        return re.sub(r" in [0-9.]+ s,", " in - s,", text).replace(str(out), "OUT")

    assert main(["sweep", *argv, "--out", str(tmp_path / "cli")]) == 0
    assert (same_text(capsys.readouterr().out, tmp_path / "cli")
            == same_text(rep.to_text(), tmp_path / "lib") + "\n")
    assert main(["sweep", "--json", *argv, "--out", str(tmp_path / "cli2")]) == 0
    d, want = _payload(capsys.readouterr().out), _want(rep.to_dict())
    assert d.pop("time_s") >= 0 and want.pop("time_s") >= 0
    _same(d, want)
    assert d["variants"] == 4 and d["cells"] == 4 * 9 and d["chunks_run"] == 1
    assert sum(d["counts"].values()) == d["cells"]


def test_fleet_json_text_and_csv_are_the_result_object(tmp_path, capsys):
    pytest.importorskip("jsbsim")
    from spiralctl.jsbsim.fleet import fleet

    res = fleet(["blank"])  # refused (JSBSim cannot load it): no map, one row

    def same_text(text):  # but for the wall time
        return re.sub(r"rows, [0-9]+ s", "rows, - s", text)

    assert main(["fleet", "--jsbsim", "blank", "--no-progress"]) == 0
    assert same_text(capsys.readouterr().out) == same_text(res.to_text()) + "\n"
    csv = tmp_path / "f.csv"
    assert main(["fleet", "--jsbsim", "blank", "--no-progress", "--json", "--csv", str(csv)]) == 0
    d, want = _payload(capsys.readouterr().out), _want(res.to_dict())
    assert d.pop("time_s") >= 0 and want.pop("time_s") >= 0
    _same(d, want)
    assert [r["aircraft"] for r in d["rows"]] == ["blank"] and d["rows"][0]["refused"]
    lines = csv.read_text().splitlines()
    assert lines[0].split(",") == list(res.columns()) and len(lines) == 2


def test_import_jsbsim_json_and_text_are_the_result_object(tmp_path, capsys):
    pytest.importorskip("jsbsim")
    from spiralctl.jsbsim.import_run import import_run

    with warnings.catch_warnings():  # (the fits' warnings: in the report too)
        warnings.simplefilter("ignore")
        rep = import_run("c172p", tmp_path / "lib.toml", V=40.0)
    assert rep.result.warnings

    def same_text(text):  # but for the times
        return re.sub(r"[0-9]+\.[0-9]+ s", "- s", text)

    out = tmp_path / "cli.toml"
    assert main(["import-jsbsim", "c172p", "--V", "40", "--out", str(out)]) == 0
    assert same_text(capsys.readouterr().out) == same_text(rep.to_text()) + f"\nwrote {out}\n"
    assert main(["import-jsbsim", "c172p", "--V", "40", "--out", str(out), "--json"]) == 0
    d, want = _payload(capsys.readouterr().out), _want(rep.to_dict())
    for k in ("time_s", "probe_time_s"):
        assert d.pop(k) > 0 and want.pop(k) > 0
    _same(d, want)
    assert d["aircraft"] == "c172p" and d["alpha_range_deg"][0] < d["alpha_stall_deg"]


@pytest.mark.parametrize("json_out", [False, True])
def test_reproduce_json_and_text_are_the_result_object(json_out, tmp_path, monkeypatch,
                                                       capsys):
    from spiralctl.reproduce import reproduce as rp

    def boom(outdir, aircraft):
        raise RuntimeError("kaput")

    def table(outdir, aircraft):
        path = outdir / "t.csv"
        path.write_text("a\n1\n")
        return [path]

    monkeypatch.setattr(rp, "REGISTRY", [rp.Producer("t", "Table 1: t", table),
                                         rp.Producer("bad", "Figure 98: bad", boom)])
    rep = rp.reproduce(tmp_path / "lib", progress=False)
    assert str(rep.error) == "bad failed: RuntimeError: kaput"
    argv = ["reproduce", "--quiet", "--out", str(tmp_path / "cli")] + (["--json"] if json_out
                                                                      else [])
    assert main(argv) == 2  # (the failure ends it, after the report)
    got = capsys.readouterr()
    assert got.err.strip() == f"spiralctl: error: {rep.error}"
    cli, lib = str(tmp_path / "cli"), str(tmp_path / "lib")
    if not json_out:
        assert (re.sub(r"[0-9.]+ s;", "- s;", got.out.replace(cli, lib))
                == re.sub(r"[0-9.]+ s;", "- s;", rep.to_text()) + "\n")
        return
    d, want = _payload(got.out.replace(cli, lib)), _want(rep.to_dict())
    assert d.pop("time_s") >= 0 and want.pop("time_s") >= 0
    for a, b in zip(d["producers"], want["producers"]):
        assert a.pop("time_s") >= 0 and b.pop("time_s") >= 0
    _same(d, want)
    assert d["error"]["message"] == str(rep.error)


def test_recover_json_and_text_are_the_result_object(capsys, monkeypatch):
    """The command renders what recovery_case returns for its arguments (computed
    once here: the command's own calls are handed the same object, after their
    arguments are checked to be the same)."""
    from spiralctl.law import case as case_module

    t = trim(default_aircraft(), 35.0, math.radians(40), math.radians(-11.5))
    case = case_module.recovery_case(t, math.radians(-5), 5.0, tau=1.0)
    calls = []

    def same_case(start, de, T, **kw):
        calls.append(1)
        assert (start.V, start.phi, start.gamma, de, T, kw.get("tau")) == \
            (t.V, t.phi, t.gamma, math.radians(-5), 5.0, 1.0)
        return case

    monkeypatch.setattr(case_module, "recovery_case", same_case)
    argv = ["recover", "--T", "5", "--delay", "1"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert text == case.to_text() + "\n"
    assert "Reaction time" in text and "Closed-loop eigenvalues" in text
    assert main(argv + ["--json"]) == 0
    d = _payload(capsys.readouterr().out)
    _same(d, _want(case.to_dict()))
    assert d["aircraft"] == t.aircraft.name and d["delay"]["tau_s"] == 1.0
    assert len(calls) == 2


def test_map_json_and_text_are_the_result_objects(capsys):
    from spiralctl.maps.map_run import run_map

    argv = ["--phi", "0:60:20", "--gamma", "-20:0:10", "--T", "5", "--no-progress",
            "--criterion", "sustained"]
    res = run_map(default_aircraft(), [35.0], (0.0, 60.0, 20.0), (-20.0, 0.0, 10.0), T=5.0,
                  criterion="sustained")
    assert main(["map"] + argv) == 0
    assert capsys.readouterr().out == res.to_text() + "\n"
    assert main(["map", "--json"] + argv) == 0
    d = json.loads(capsys.readouterr().out)
    want = json.loads(json.dumps(res.to_dict()))
    assert {k: v for k, v in d.items() if k not in ("command", "version", "files")} == want
    assert sum(d["counts"].values()) == d["cells"] == 4 * 3


def test_simulate_json_and_text_are_the_result_objects(capsys):
    from spiralctl.analysis.reports import elevator_step

    t = trim(default_aircraft(), 35.0, math.radians(40), math.radians(-11.5))
    step = elevator_step(t, math.radians(-5), 5.0)
    assert main(["simulate", "--T", "5"]) == 0
    assert capsys.readouterr().out == step.to_text() + "\n"
    assert main(["simulate", "--T", "5", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    want = json.loads(json.dumps(step.to_dict()))
    for k, v in want.items():
        assert d[k] == pytest.approx(v) if isinstance(v, float) else d[k] == v, k


def test_eig_and_hq_are_the_result_objects(capsys):
    from spiralctl.analysis.reports import hq_report, mode_report

    ac = default_aircraft()
    rep = mode_report(trim(ac, 35.0, math.radians(40), math.radians(-11.5)))
    assert main(["eig"]) == 0
    assert capsys.readouterr().out == rep.to_text() + "\n"
    hq = hq_report(ac, [30.0, 35.0], [0.0, 20.0], 0.0)
    assert main(["hq", "--V", "30:35:5", "--phi", "0:20:20"]) == 0
    assert capsys.readouterr().out == hq.to_text() + "\n"
    assert main(["hq", "--V", "30:35:5", "--phi", "0:20:20", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["cells"] == json.loads(json.dumps(hq.to_dict()))["cells"]
    assert len(d["cells"]) == 4 and {"V_m_s", "phi_deg", "roll_tau_s"} <= set(d["cells"][0])
