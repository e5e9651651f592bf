"""The sweep store cannot rot silently: every kind of damage to a part or to the
manifest is detected by ``load`` and by ``run_sweep(..., resume=True)``, which
recomputes the damaged chunks and ends with the bytes of a fresh run, or
refuses (exit 2 at the command line) naming the part or the manifest.

The chunks are classified by a stand-in for the map engine (a pure function of
the cell, as the engine is), so that the twelve kinds of damage run in about a
second; ``test_cli_resume_recomputes_a_flipped_class`` runs the real engine
through the command line once.
"""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sweep_rows import fake_rows, fake_store

from spiralctl.errors import InputError
from spiralctl.sweep import executors, store, variants
from spiralctl.sweep.executors import run_sweep
from spiralctl.sweep.store import load, verify
from spiralctl.sweep.variants import SweepSpec, variants_monte_carlo


@pytest.fixture
def fake_engine(monkeypatch):
    monkeypatch.setattr(executors, "chunk_rows", fake_rows)


@pytest.fixture(scope="module")
def spec(ac):
    return SweepSpec(ac, [35.0], np.radians([10.0, 30.0, 50.0]), np.radians([-20.0, -10.0, 0.0]),
                     variants=variants_monte_carlo(ac, 2, 0.2, 5), criterion={"T": 3.0},
                     chunk_size=4)


def parts(out):
    return {p.name: p.read_bytes() for p in sorted((Path(out) / "parts").glob("part-*.csv"))}


def _lines(p):
    return p.read_bytes().splitlines(keepends=True)


def _edit_manifest(out, fn):
    m = out / "manifest.json"
    d = json.loads(m.read_text())
    fn(d)
    m.write_text(json.dumps(d))


def _replace(field, old, new):
    def damage(out):
        p = out / "parts" / "part-000001.csv"
        ls = _lines(p)
        cols = ls[2].decode().split(",")
        i = variants.COLUMNS.index(field)
        assert cols[i] == old, cols
        cols[i] = new
        ls[2] = ",".join(cols).encode()
        p.write_bytes(b"".join(ls))
    return damage


P1 = "part-000001.csv"
# (kind, damage(out), names the part or file in the report)
DAMAGE = [
    ("truncate a part", lambda o: (o / "parts" / P1).write_bytes(
        (o / "parts" / P1).read_bytes()[:150]), P1),
    ("delete a row", lambda o: (o / "parts" / P1).write_bytes(
        b"".join(_lines(o / "parts" / P1)[:2] + _lines(o / "parts" / P1)[3:])), P1),
    ("flip a class", _replace("class", "not_recovered", "recovered"), P1),
    ("cell number out of range", _replace("cell", "5", "9999"), P1),
    ("variant index out of range", _replace("variant", "0", "7"), P1),
    ("append garbage", lambda o: open(o / "parts" / P1, "ab").write(b"1,2,3,garbage\n"), P1),
    ("empty file", lambda o: (o / "parts" / P1).write_bytes(b""), P1),
    ("binary junk", lambda o: (o / "parts" / P1).write_bytes(os.urandom(300)), P1),
    ("swap two parts", lambda o: (
        (o / "parts" / "x").write_bytes((o / "parts" / P1).read_bytes()),
        (o / "parts" / P1).write_bytes((o / "parts" / "part-000002.csv").read_bytes()),
        os.replace(o / "parts" / "x", o / "parts" / "part-000002.csv")), P1),
    ("delete a part", lambda o: (o / "parts" / P1).unlink(), None),
    ("edit a checksum in the manifest", lambda o: _edit_manifest(
        o, lambda d: d["parts"][P1].update(sha256="0" * 64)), P1),
    ("edit a row count in the manifest", lambda o: _edit_manifest(
        o, lambda d: d["parts"][P1].update(rows=3)), P1),
    ("drop a part's entry from the manifest", lambda o: _edit_manifest(
        o, lambda d: d["parts"].pop(P1)), None),
    ("edit the cell count in the manifest", lambda o: _edit_manifest(
        o, lambda d: d.update(n_cells=17)), "manifest.json"),
    ("a symbolic link to a device as a part", lambda o: (
        (o / "parts" / P1).unlink(), os.symlink("/dev/zero", o / "parts" / P1)), P1),
]


@pytest.fixture(scope="module")
def fresh(spec, tmp_path_factory):
    out = fake_store(spec, tmp_path_factory.mktemp("fresh") / "s")
    assert spec.n_chunks == 5 and not verify(out)
    return out


@pytest.mark.parametrize("kind,damage,named", DAMAGE, ids=[d[0] for d in DAMAGE])
def test_damage_is_detected_and_recomputed(kind, damage, named, spec, fresh, tmp_path,
                                           fake_engine, recwarn):
    out = tmp_path / "s"
    shutil.copytree(fresh, out, symlinks=True)
    damage(out)
    if named == "manifest.json":
        with pytest.raises(InputError, match="manifest.json: damaged manifest"):
            load(out)
    elif named:
        bad = [n for n, _r in verify(out)]
        assert named in bad and len(bad) == (2 if kind == "swap two parts" else 1), bad
        with pytest.raises(InputError, match=named.replace(".", r"\.") + ": damaged part"):
            load(out)
    else:
        assert not load(out).complete  # a missing or unrecorded part: incomplete, no more
    info = run_sweep(spec, out, resume=True)
    # a damaged manifest header is rewritten from the definition; parts are recomputed
    assert info["chunks_run"] == {"manifest.json": 0, "swap two parts": 2}.get(
        named if named == "manifest.json" else kind, 1)
    assert parts(out) == parts(fresh)
    res, ref = load(out), load(fresh)
    assert res.complete
    for f in ("cell", "variant", "classification"):
        assert np.array_equal(getattr(res, f), getattr(ref, f)), f
    for f in ("t_recovery", "step", "phi", "height_lost"):
        assert np.array_equal(getattr(res, f), getattr(ref, f), equal_nan=True), f
    if named:
        msgs = [str(w.message) for w in recwarn]
        assert any("damaged" in m and named in m for m in msgs), msgs
    assert not verify(out)


def test_damaged_read_only_store_is_refused_naming_the_part(spec, fresh, tmp_path,
                                                            fake_engine, monkeypatch):
    out = tmp_path / "s"
    shutil.copytree(fresh, out)
    _replace("class", "not_recovered", "stall_limited")(out)
    monkeypatch.setattr(store.os, "access", lambda *a, **k: False)  # as a read-only mount
    with pytest.raises(InputError, match=r"read-only and holds damaged data: "
                                         r"part-000001\.csv \(checksum mismatch\)"):
        run_sweep(spec, out, resume=True)
    assert (out / "parts" / P1).exists()  # nothing removed


def test_unreadable_manifest_is_refused_naming_it(spec, fresh, tmp_path, fake_engine):
    out = tmp_path / "s"
    shutil.copytree(fresh, out)
    (out / "manifest.json").write_bytes(b"\x00\xff{")
    with pytest.raises(InputError, match=r"manifest\.json: damaged or unreadable"):
        run_sweep(spec, out, resume=True)
    with pytest.raises(InputError, match=r"manifest\.json: damaged or unreadable"):
        load(out)


def test_killed_between_journal_and_part_is_recomputed(spec, fresh, tmp_path, fake_engine):
    """The entry of a part lands in the journal before the part: a part on disk always
    has one; an entry without its part is a chunk still to run."""
    out = tmp_path / "s"
    shutil.copytree(fresh, out)
    (out / "parts" / P1).unlink()
    with open(out / "manifest.parts.jsonl", "a") as fh:
        fh.write(json.dumps({"part": P1, "sha256": "1" * 64, "rows": 4}) + "\n{torn")
    assert not verify(out)
    info = run_sweep(spec, out, resume=True)
    assert info["chunks_run"] == 1 and parts(out) == parts(fresh)
    assert not (out / "manifest.parts.jsonl").exists()  # folded into the manifest


def test_cli_resume_recomputes_a_flipped_class(tmp_path, capsys):
    """The real engine through the command line: a flipped class is found, reported on
    one line and recomputed; the store ends as a fresh run's (byte for byte)."""
    from spiralctl.cli import main

    argv = ["sweep", "--phi", "20:40:20", "--gamma", "-10:0:10", "--T", "3", "--chunk-size",
            "2", "--no-progress", "--out"]
    a = tmp_path / "a"
    assert main(argv + [str(a)]) == 0
    b = tmp_path / "b"
    shutil.copytree(a, b)
    p = b / "parts" / P1
    text = p.read_text()
    cls = [c for c in ("not_recovered", "stall_limited", "trim_infeasible", "recovered")
           if c in text][0]
    p.write_text(text.replace(cls, "numerical_fault", 1))
    capsys.readouterr()
    assert main(argv + [str(b), "--resume"]) == 0
    out, err = capsys.readouterr()
    assert "1 run" in out
    assert re.search(r"spiralctl: warning: .*part-000001\.csv is damaged \(checksum", err)
    assert parts(a) == parts(b)
    # the damage and the warning through python -m spiralctl: one line on stderr
    p.write_text(text.replace(cls, "numerical_fault", 1))
    r = subprocess.run([sys.executable, "-m", "spiralctl", *argv, str(b), "--resume"],
                       capture_output=True, text=True, timeout=120)
    # (the kernel's notice of a first compilation, when no test before this one in the
    # run compiled it, is a line of its own: not this test's business)
    err = "".join(line for line in r.stderr.splitlines(keepends=True)
                  if not line.startswith(("spiralctl: compiling the map kernel once",
                                          "spiralctl: waiting for another process")))
    assert r.returncode == 0 and err == ("spiralctl: warning: sweep: part-000001.csv is "
                                         "damaged (checksum mismatch); recomputing it\n")
    assert parts(a) == parts(b)


def test_store_of_the_first_format_is_read_and_upgraded(spec, fresh, tmp_path, fake_engine):
    """A store written before the checksums (format 1): its parts are checked by the
    schema alone, and --resume records their checksums without recomputing them."""
    out = tmp_path / "s"
    shutil.copytree(fresh, out)
    _edit_manifest(out, lambda d: (d.pop("parts"), d.update(format="spiralctl-sweep-1")))
    assert load(out).complete
    _replace("class", "not_recovered", "recovered")(out)  # schema-valid: undetectable in v1
    assert load(out).complete
    (out / "parts" / "part-000002.csv").write_bytes(b"cell\n1\n")  # schema-invalid: found
    with pytest.raises(InputError, match=r"part-000002\.csv: damaged part"):
        load(out)
    with pytest.warns(store.SweepWarning, match=r"part-000002\.csv is damaged"):
        info = run_sweep(spec, out, resume=True)
    assert info["chunks_run"] == 1
    man = json.loads((out / "manifest.json").read_text())
    assert man["format"] == variants.FORMAT and len(man["parts"]) == spec.n_chunks
    assert not verify(out)
