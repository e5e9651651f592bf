"""The sweep store reads only regular files of its own, capped in size, and writes or
removes nothing outside its folder.

A FIFO or a device (or a link to one) as the manifest, the journal or a part, a
journal or a manifest far larger than a sweep writes, a manifest nested 100000 deep,
a ``parts`` that is a link to another folder: each is one line naming the file (exit
code 2 at the command line), within a second, and every file outside the store is
as it was. The chunks are classified by the stand-in engine of test_store.py.
"""

import os
import shutil
import signal

import numpy as np
import pytest

from sweep_rows import fake_rows, fake_store

from spiralctl.errors import InputError
from spiralctl.io.read import CAPS
from spiralctl.sweep import executors, store
from spiralctl.sweep.executors import run_sweep
from spiralctl.sweep.store import load, verify
from spiralctl.sweep.variants import SweepSpec

JOURNAL = "manifest.parts.jsonl"


@pytest.fixture(scope="module")
def spec(ac):
    return SweepSpec(ac, [35.0], np.radians([10.0, 30.0, 50.0]), np.radians([-20.0, 0.0]),
                     criterion={"T": 3.0}, chunk_size=2)


@pytest.fixture(scope="module")
def fresh(spec, tmp_path_factory):
    out = fake_store(spec, tmp_path_factory.mktemp("fresh") / "s")
    assert spec.n_chunks == 3 and not verify(out)
    return out


@pytest.fixture
def out(fresh, tmp_path, monkeypatch):
    monkeypatch.setattr(executors, "chunk_rows", fake_rows)
    o = tmp_path / "s"
    shutil.copytree(fresh, o)
    return o


@pytest.fixture
def deadline():
    """Fail, not hang, if a read blocks (a FIFO opened for reading waits for a writer)."""
    def expired(*_a):
        raise TimeoutError("a read blocked for 20 s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, 20.0)
    yield
    signal.setitimer(signal.ITIMER_REAL, 0)
    signal.signal(signal.SIGALRM, old)


def _snapshot(folder):
    return {p: (p.read_bytes() if p.is_file() and not p.is_symlink() else os.readlink(p)
                if p.is_symlink() else None) for p in sorted(folder.rglob("*"))}


def _fifo(path):
    if path.exists():
        path.unlink()
    os.mkfifo(path)


def _zero(path):
    if path.exists():
        path.unlink()
    os.symlink("/dev/zero", path)


def _huge_journal(path):
    with open(path, "wb") as fh:  # sparse: a journal of 300 MB (of zero bytes)
        fh.truncate(300 << 20)


def _huge_manifest(path):
    with open(path, "wb") as fh:
        fh.truncate(63 << 20)


def _deep(path):
    path.write_bytes(b"[" * 100000)


# (what, file in the store, damage, the reason in the message)
HOSTILE = [
    ("journal is a link to /dev/zero", JOURNAL, _zero,
     "is a symbolic link, not a regular file; a sweep's journal must be a regular file inside"),
    ("journal is a FIFO", JOURNAL, _fifo, "is a FIFO, not a regular file"),
    ("journal of 300 MB", JOURNAL, _huge_journal,
     "file is 314572800 bytes, larger than the 9728 bytes a sweep's journal may have for 3 "
     "parts"),
    ("manifest is a FIFO", "manifest.json", _fifo, "is a FIFO, not a regular file"),
    ("manifest is a link to /dev/zero", "manifest.json", _zero, "is a symbolic link"),
    ("manifest of 63 MB", "manifest.json", _huge_manifest,
     f"larger than the {CAPS['manifest']} bytes a sweep's manifest may have"),
    ("manifest nested 100000 deep", "manifest.json", _deep,
     "damaged or unreadable manifest (nested 100000 deep, more than the 32 levels"),
]


@pytest.mark.parametrize("what,name,damage,reason", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_hostile_file_is_refused_by_load_verify_and_resume(what, name, damage, reason, out,
                                                           spec, deadline):
    damage(out / name)
    before = _snapshot(out)
    for call in (lambda: load(out), lambda: verify(out),
                 lambda: run_sweep(spec, out, resume=True)):
        with pytest.raises(InputError) as e:
            call()
        msg = str(e.value)
        assert f"{out / name}: " in msg and reason in msg and "\n" not in msg, msg
    assert _snapshot(out) == before  # nothing removed, nothing written


@pytest.mark.parametrize("target", ["another folder", "a file"])
def test_parts_that_is_not_a_folder_of_the_store_is_refused_and_nothing_outside_changes(
        target, out, spec, tmp_path):
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "part-000001.csv").write_bytes(b"not the store's\n")
    (victim / ".tmp-keep").write_bytes(b"not the store's either\n")
    shutil.rmtree(out / "parts")
    if target == "another folder":
        os.symlink(victim, out / "parts")
    else:
        (out / "parts").write_bytes(b"")
    outside = _snapshot(victim)
    for call in (lambda: run_sweep(spec, out, resume=True), lambda: load(out),
                 lambda: verify(out)):
        with pytest.raises(InputError, match=r"parts: is (a symbolic link|a regular file), "
                                             r"not a folder; a sweep's parts must be "
                                             r"in a real folder inside it"):
            call()
    assert _snapshot(victim) == outside


def test_a_part_swapped_for_a_link_is_recomputed_and_its_target_untouched(out, spec,
                                                                          tmp_path, recwarn):
    victim = tmp_path / "victim.csv"
    victim.write_bytes((out / "parts" / "part-000001.csv").read_bytes())
    ref = (out / "parts" / "part-000001.csv").read_bytes()
    (out / "parts" / "part-000001.csv").unlink()
    os.symlink(victim, out / "parts" / "part-000001.csv")
    assert verify(out) == [("part-000001.csv", "is a symbolic link, not a regular file; a "
                                               "sweep's part must be a regular file inside its "
                                               "folder")]
    info = run_sweep(spec, out, resume=True)
    assert info["chunks_run"] == 1
    p = out / "parts" / "part-000001.csv"
    assert not p.is_symlink() and p.read_bytes() == ref and victim.read_bytes() == ref


def test_the_journal_is_never_appended_through_a_link(out, spec, tmp_path):
    """A journal that became a link while the sweep runs (after its check) is refused
    at the next write: the file the link names is unchanged."""
    victim = tmp_path / "victim.txt"
    victim.write_bytes(b"keep\n")
    os.symlink(victim, out / JOURNAL)
    with pytest.raises(InputError, match="journal must be a regular file inside its folder"):
        store.write_part(out, 0, fake_rows(spec, 0))
    assert victim.read_bytes() == b"keep\n"


def test_a_sweep_whose_manifest_would_exceed_its_cap_is_refused_before_any_work(
        spec, tmp_path, monkeypatch):
    monkeypatch.setitem(CAPS, "manifest", 2000)
    with pytest.raises(InputError, match="the sweep's manifest would be about .* bytes, more "
                                         "than the 2000 bytes"):
        run_sweep(spec, tmp_path / "s")
    assert not (tmp_path / "s").exists()


def test_a_journal_as_large_as_a_sweep_writes_is_read(out, spec):
    """The journal's cap is above what the sweep writes: every part's line, twice."""
    entries = store.read_entries(out, store.manifest_doc(out))
    assert set(entries) == {f"part-{k:06d}.csv" for k in range(spec.n_chunks)}
    import json

    text = "".join(json.dumps({"part": n, **e}) + "\n" for n, e in entries.items()) * 2
    assert len(text) < CAPS["journal_per_part"] * spec.n_chunks
    (out / JOURNAL).write_text(text)
    assert store.read_entries(out, store.manifest_doc(out)) == entries
