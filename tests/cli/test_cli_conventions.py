"""One style on every command: the progress flag, the cell limit, path options, hints
for a misspelt option, errors with --json, and timings that agree."""

import json
import re

import pytest

from spiralctl.cli import COMMANDS, build_parser, main
from spiralctl.cli import common as cli_common


def _subparsers():
    p = build_parser()
    (sub,) = [a for a in p._actions if a.dest == "command"]
    return sub.choices


#: The commands that show progress (a bar, or a line per aircraft) on stderr.
PROGRESS = ("map", "sweep", "reproduce", "fleet")


@pytest.mark.parametrize("command", PROGRESS)
def test_one_progress_flag_with_quiet_as_its_alias(command):
    sp = _subparsers()[command]
    (act,) = [a for a in sp._actions if "--no-progress" in a.option_strings]
    assert set(act.option_strings) == {"--no-progress", "--quiet"}
    need = {"sweep": ["--out", "s"]}.get(command, [])
    for flag in ("--no-progress", "--quiet"):
        assert sp.parse_args(need + [flag]).no_progress is True
    assert sp.parse_args(need).no_progress is False


def test_no_other_progress_spellings():
    for name, sp in _subparsers().items():
        dests = {a.dest for a in sp._actions}
        assert "quiet" not in dests, name  # --quiet is the alias, never a flag of its own
        has = any("--no-progress" in a.option_strings for a in sp._actions)
        assert has == (name in PROGRESS), name


SMALL = ["map", "--phi", "0:10:10", "--gamma", "-5:0:5", "--V", "30", "--V", "35", "--T", "3",
         "--no-progress"]  # 8 cells


def test_the_cell_limit_error_points_to_limit_not_force(capsys):
    assert main(SMALL + ["--limit", "cells=5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" not in err
    assert "8 cells is more than the maximum of 5 (raise it with --limit cells=8)" in err


def test_force_is_a_deprecated_alias_of_limit(capsys):
    assert main(SMALL + ["--limit", "cells=5", "--force"]) == 0
    cap = capsys.readouterr()
    assert "8 cells" in cap.out
    warn = [ln for ln in cap.err.splitlines() if "--force" in ln]
    assert warn == ["spiralctl: warning: map --force is deprecated: give --limit cells=8 (or "
                    "more) instead"]
    (act,) = [a for a in _subparsers()["map"]._actions if "--force" in a.option_strings]
    assert act.help.startswith("deprecated, use --limit cells=N")
    assert main(SMALL + ["--limit", "cells=8"]) == 0  # the one way: no warning
    assert "warning" not in capsys.readouterr().err


def _path_options():
    for name, sp in _subparsers().items():
        for a in sp._actions:
            if a.option_strings and a.metavar and re.search(r"FILE|DIR", str(a.metavar)):
                yield name, a


def test_every_path_option_is_checked():
    found = list(_path_options())
    assert len(found) >= 20
    for name, a in found:
        assert a.type is cli_common.path_arg, (name, a.option_strings)


_REQUIRED = {"sweep": ["--out", "s"], "import-jsbsim": ["c172p", "--out", "x.toml"],
             "crosscheck": ["--jsbsim", "c172p"]}


@pytest.mark.parametrize("name, opt", sorted({(n, a.option_strings[0])
                                              for n, a in _path_options()}))
def test_an_empty_path_is_refused_in_one_line(name, opt, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = [name] + [x for x in _REQUIRED.get(name, []) if x != opt]
    if opt in _REQUIRED.get(name, []):  # drop the required value too
        i = _REQUIRED[name].index(opt)
        argv = [name] + _REQUIRED[name][:i] + _REQUIRED[name][i + 2:]
    for form in ([opt, ""], [f"{opt}="], [opt, "  "]):
        assert main(argv + form) == 2
        cap = capsys.readouterr()
        assert cap.out == ""
        assert cap.err == (f"spiralctl: error: {name}: argument {opt}: an empty path "
                           f"{form[-1].partition('=')[2] if '=' in form[-1] else form[-1]!r}: "
                           "give a file or folder name\n")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv, hint", [
    (["trim", "--v", "35"], "--V"),
    (["trim", "--bank", "40"], "--phi"),
    (["simulate", "--flight-path", "-5"], "--gamma"),
    (["eig", "--Phi", "20"], "--phi"),
    (["map", "--gama", "-5:0:5"], "--gamma"),
    (["recover", "--horizon", "5"], "--T"),
    (["map", "--bank=40"], "--phi"),
    (["fleet", "--quite"], "--quiet"),  # (an alias is an option too)
    (["mpa"], "map"),
    (["map", "--criterion", "eq2"], "eq21"),
    (["sweep", "--out", "s", "--vary", "cnb=0.05:0.08:0.03"], "Cnb"),
    (["sweep", "--out", "s", "--vary", "Cbn=0.05"], "Cnb"),
])
def test_a_misspelling_gets_a_hint(argv, hint, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spiralctl: error: ")
    assert f"(did you mean {hint}?)" in err


def test_no_hint_when_nothing_is_close(capsys):
    assert main(["trim", "--zzzz", "1"]) == 2
    err = capsys.readouterr().err
    assert err == "spiralctl: error: trim: unrecognized arguments: --zzzz 1\n"


def test_an_alias_hints_only_an_option_the_command_has(capsys):
    # hq has --V but no --de: '--elevator' is not turned into an option hq lacks
    assert main(["hq", "--elevator", "3"]) == 2
    assert "did you mean" not in capsys.readouterr().err


@pytest.mark.parametrize("argv, kind, words", [
    (["trim", "--json", "--phi", "95"], "InputError", "bank phi must be within"),
    (["trim", "--json", "--bank", "40"], "UsageError", "did you mean --phi?"),
    (["map", "--json", "--plot", ""], "UsageError", "argument --plot: an empty path"),
    (["simulate", "--json", "--T", "5", "--csv", "/nonexistent-dir/r.csv"], "OutputError",
     "does not exist"),
    (SMALL + ["--json", "--limit", "cells=5"], "UsageError", "raise it with --limit cells=8"),
])
def test_json_errors_are_one_object_on_stdout(argv, kind, words, capsys):
    assert main(argv) == 2
    cap = capsys.readouterr()
    d = json.loads(cap.out)  # the whole of stdout is one JSON object
    assert d["command"] == argv[0] and d["version"] == cli_common.package_version()
    assert set(d) == {"command", "version", "error"}
    assert set(d["error"]) == {"type", "message"}
    assert d["error"]["type"] == kind and words in d["error"]["message"]
    assert cap.err == f"spiralctl: error: {d['error']['message']}\n"  # the same one line
    assert main([a for a in argv if a != "--json"]) == 2  # without --json: stderr only
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err.count("\n") == 1


def test_json_failure_of_reproduce_is_one_object(tmp_path, monkeypatch, capsys):
    from spiralctl.reproduce import reproduce as rp

    def boom(outdir, aircraft):
        raise RuntimeError("kaput")

    monkeypatch.setattr(rp, "REGISTRY", [rp.Producer("bad", "Figure 98: bad", boom)])
    # (the one producer flies no map: the kernel's loading, a first compilation on a
    # fresh install, is not this test's business)
    from spiralctl.maps import kernel

    monkeypatch.setattr(kernel, "prepare", lambda *a, **k: None)
    assert main(["reproduce", "--json", "--quiet", "--out", str(tmp_path / "o")]) == 2
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["error"] == {"type": "ReproduceError", "message": "bad failed: RuntimeError: kaput"}
    assert d["producers"][0]["error"] == "RuntimeError: kaput"
    assert cap.err.splitlines()[-1] == "spiralctl: error: bad failed: RuntimeError: kaput"


def test_every_command_reports_json_errors(capsys):
    for name in COMMANDS:
        assert main([name, "--json", "--no-such-option"]) == 2
        d = json.loads(capsys.readouterr().out)
        assert d["command"] == name and d["error"]["type"] == "UsageError"


def test_import_jsbsim_prints_the_probe_time_its_file_records(tmp_path, capsys):
    pytest.importorskip("jsbsim")
    out = tmp_path / "c.toml"
    assert main(["import-jsbsim", "c172p", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    (said,) = re.findall(r"evaluations in ([0-9.]+) s", text)
    (filed,) = re.findall(r"run_ic\(\) evaluations in ([0-9.]+) s", out.read_text())
    assert said == filed
    assert main(["import-jsbsim", "c172p", "--json", "--out", str(out)]) == 0
    d = json.loads(capsys.readouterr().out)
    (filed,) = re.findall(r"run_ic\(\) evaluations in ([0-9.]+) s", out.read_text())
    assert f"{d['probe_time_s']:.2f}" == filed
    assert d["time_s"] >= d["probe_time_s"] > 0
