"""spiralctl fleet: one importable and one refused aircraft, the JSON, the ranking, --resume."""

import json
import math
import os

import pytest

jsbsim = pytest.importorskip("jsbsim")

from spiralctl.cli import main  # noqa: E402
from spiralctl.jsbsim import fleet as F  # noqa: E402


def _run(capsys, *argv):
    rc = main(["fleet", "--no-progress", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    """``fleet --jsbsim c172p,blank --out DIR --json``, once for the module."""
    import contextlib
    import io

    d = tmp_path_factory.mktemp("fleet")
    buf, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(err):
        rc = main(["fleet", "--no-progress", "--jsbsim", "c172p,blank", "--out", str(d / "out"),
                   "--csv", str(d / "f.csv"), "--plot", str(d / "f.png"), "--json"])
    return rc, json.loads(buf.getvalue()), err.getvalue(), d


@pytest.mark.slow
def test_one_importable_one_refused(first_run):
    rc, doc, err, d = first_run
    assert rc == 0, err
    assert "Traceback" not in err
    rows = doc["rows"]
    c172 = [r for r in rows if r["aircraft"] == "c172p"]
    blank = [r for r in rows if r["aircraft"] == "blank"]
    assert [r["speed_factor"] for r in c172] == [1.3, 1.6]
    assert len(blank) == 1 and blank[0]["refused"]
    assert "\n" not in blank[0]["refused"] and "blank" in blank[0]["refused"]
    assert rows[-1]["aircraft"] == "blank"  # the refused rank last
    for r in c172:
        assert r["refused"] is None
        for k in F.ROW_KEYS:  # (speeds named with their unit in the JSON)
            assert {"V": "V_m_s", "V_stall": "V_stall_m_s"}.get(k, k) in r
        assert math.isclose(r["V_m_s"], round(r["speed_factor"] * r["V_stall_m_s"], 1))
        assert 20 < r["V_stall_m_s"] < 35  # a Cessna 172's 1-g stall speed [m/s]
        for k in ("roll_level", "spiral_level", "dutch_roll_level"):
            assert r["hq"][k] in (1, 2, 3, 4)
        cs = r["models"]["constant-speed"]
        assert set(cs["boundary_deg"]) == set(cs["reach_deg"]) == {"-5", "-10", "-20"}
        for k, b in cs["boundary_deg"].items():
            assert b is None or b <= cs["reach_deg"][k]
        assert cs["map_cells"] == 36 * 3
        assert isinstance(cs["law"]["recovers_all"], bool)
        assert cs["law"]["worst_height_lost_m"] > 0
        assert cs["delay"]["tau_s"] == 2.0
        assert cs["delay"]["height_lost_m"] > cs["law"]["worst_height_lost_m"]
        assert "speed-free" in r["models"]  # the c172p file has a drag model
        assert r["crosscheck"]["worst_gap"] >= 0
    for k in ("command", "version", "settings", "rows", "files", "time_s"):
        assert k in doc
    assert (d / "f.csv").read_text().count("\n") == 1 + len(rows)
    assert (d / "f.png").stat().st_size > 1000
    assert json.loads((d / "out" / "c172p.json").read_text())["aircraft"] == "c172p"


@pytest.mark.slow
def test_ranked_by_the_boundary_at_minus_10(first_run):
    rows = first_run[1]["rows"]
    b = [r["models"]["constant-speed"]["boundary_deg"]["-10"] for r in rows
         if r["refused"] is None]
    numbers = [x for x in b if x is not None]
    assert numbers == sorted(numbers)
    assert b[:len(numbers)] == numbers  # rows without a boundary after those with one


@pytest.mark.slow
def test_resume_reuses_a_good_file_and_recomputes_a_corrupt_one(first_run, capsys):
    _rc, doc, _err, d = first_run
    out = d / "out"
    path = out / "c172p.json"
    before = path.stat().st_mtime_ns
    rc, text, err = _run(capsys, "--jsbsim", "c172p", "--out", str(out), "--resume", "--json")
    assert rc == 0, err
    again = json.loads(text)
    assert again["reused"] == ["c172p"]
    assert path.stat().st_mtime_ns == before
    assert again["rows"] == [r for r in doc["rows"] if r["aircraft"] == "c172p"]
    path.write_text('{"aircraft": "c172p", "rows": [')  # a file cut short
    rc, text, err = _run(capsys, "--jsbsim", "c172p", "--out", str(out), "--resume", "--json")
    assert rc == 0, err
    again = json.loads(text)
    assert again["reused"] == []
    assert F.load_done(path, "c172p", F._settings(F.SPEED_FACTORS, doc_phi(doc), F.GAMMAS,
                                                  F.TAU, True, 1000.0, 20.0)) is not None
    assert not [p for p in os.listdir(out) if p.endswith(".tmp")]


@pytest.mark.slow
def test_scheduler_gives_the_in_process_table_and_resumes(first_run, capsys, tmp_path):
    """fleet --scheduler on a local Dask cluster: the same rows and CSV as in process;
    --resume with --scheduler sends only the aircraft whose file is missing."""
    distributed = pytest.importorskip("distributed")
    from spiralctl.maps import kernel

    _rc, doc, _err, d = first_run
    out = tmp_path / "out"
    try:
        with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                      protocol="tcp://", host="127.0.0.1",
                                      dashboard_address=None) as cluster:
            addr = cluster.scheduler_address
            assert addr.startswith("tcp://127.0.0.1:")
            rc, text, err = _run(capsys, "--jsbsim", "c172p,blank", "--out", str(out),
                                 "--csv", str(tmp_path / "f.csv"), "--scheduler", addr,
                                 "--scheduler-timeout", "30", "--json")
            assert rc == 0, err
            remote = json.loads(text)
            assert remote["rows"] == doc["rows"]
            assert remote["settings"] == doc["settings"]
            assert (tmp_path / "f.csv").read_text() == (d / "f.csv").read_text()
            assert sorted(os.listdir(out)) == ["blank.json", "c172p.json"]

            (out / "blank.json").unlink()
            before = (out / "c172p.json").stat().st_mtime_ns
            rc, text, err = _run(capsys, "--jsbsim", "c172p,blank", "--out", str(out),
                                 "--resume", "--scheduler", addr, "--json")
            assert rc == 0, err
            again = json.loads(text)
            assert again["reused"] == ["c172p"]
            assert (out / "c172p.json").stat().st_mtime_ns == before
            assert again["rows"] == doc["rows"]
            assert (out / "blank.json").exists()
    finally:
        kernel.set_threads(kernel.cores())  # the worker ran in this process


@pytest.mark.parametrize("argv", [
    ["--jsbsim", "blank", "--scheduler", "tcp://127.0.0.1:1", "--scheduler-timeout", "5"],
    ["--jsbsim", "blank", "--scheduler", "127.0.0.1:8786"],
    ["--jsbsim", "blank", "--scheduler-timeout", "5"],
])
def test_bad_scheduler_is_one_line_and_code_2(capsys, argv):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("spiralctl: error:"), err
    assert "Traceback" not in err


def doc_phi(doc):
    return [math.radians(x) for x in doc["settings"]["phi_grid_deg"]]


def test_load_done_rejects_what_it_cannot_trust(tmp_path):
    s = F._settings(F.SPEED_FACTORS, [0.0, 0.1], F.GAMMAS, F.TAU, True, 1000.0, 20.0)
    p = tmp_path / "x.json"
    good = {"aircraft": "x", "format": F.FILE_FORMAT, "settings": s, "rows": [{"aircraft": "x", "refused": "no"}]}
    p.write_text(json.dumps(good))
    assert F.load_done(p, "x", s) == good["rows"]
    assert F.load_done(p, "y", s) is None  # another aircraft's file
    s2 = dict(s, tau=3.0)
    assert F.load_done(p, "x", s2) is None  # other settings
    p.write_text(json.dumps(dict(good, format=F.FILE_FORMAT - 1)))
    assert F.load_done(p, "x", s) is None  # another layout
    p.write_text(json.dumps(dict(good, rows=[{"aircraft": "x", "refused": None}])))
    assert F.load_done(p, "x", s) is None  # a row without its keys
    p.write_text("{not json")
    assert F.load_done(p, "x", s) is None
    assert F.load_done(tmp_path / "missing.json", "x", s) is None


def test_rank_key_orders_by_the_boundary():
    g = F.RANK_GAMMA

    def row(name, b, reach=None):
        return {"aircraft": name, "refused": None, "speed_factor": 1.3,
                "models": {"constant-speed": {"gammas": [g], "boundary": [b],
                                              "reach": [reach]}}}
    rows = [{"aircraft": "r", "refused": "no"}, row("a", None, 0.2), row("b", 0.9),
            row("c", 0.3), row("d", None, 1.2),
            {"aircraft": "e", "refused": None, "speed_factor": 1.3,
             "models": {"constant-speed": {"not_run": "failed"}}}]
    assert [r["aircraft"] for r in sorted(rows, key=F.rank_key)] == ["c", "b", "d", "a", "e",
                                                                     "r"]


@pytest.mark.parametrize("argv", [
    ["--jsbsim", "c172p,nosuchplane"],
    ["--resume"],
    ["--jsbsim", "c172p", "--csv", "/nonexistent-dir/x.csv"],
    ["--jsbsim", "c172p", "--plot", "/nonexistent-dir/x.png"],
])
def test_bad_input_is_one_line_and_code_2(capsys, argv):
    rc, out, err = _run(capsys, *argv)
    assert rc == 2
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("spiralctl: error:"), err
    assert "Traceback" not in err


def test_unwritable_out_dir_is_one_line_and_code_2(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("")
    rc, out, err = _run(capsys, "--jsbsim", "blank", "--out", str(f / "sub"))
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith("spiralctl: error:"), err
