"""Sweep engine (spiralctl.sweep): executors agree cell for cell, nothing is lost
when a sweep or a Dask worker is killed, resume neither recomputes nor duplicates,
variants are reproducible from their seed.

All clusters and connections are on 127.0.0.1.
"""

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from spiralctl import cli
from spiralctl.errors import InputError
from spiralctl.maps.recovery import recovery_map
from spiralctl.sweep.executors import run_sweep
from spiralctl.sweep.store import load
from spiralctl.sweep.sweep_run import sweep_spec
from spiralctl.sweep.variants import SweepSpec, variants_monte_carlo, variants_vary

# Two Monte Carlo variants x 30 cells, T = 5 s, chunks of 7: 9 chunks; chunk 4
# (cells 28-34) holds cells of both variants.
ARGV = ["sweep", "--phi", "10:60:10", "--gamma", "-20:0:5", "--T", "5", "--monte-carlo", "2",
        "--perturb", "0.2", "--seed", "7", "--chunk-size", "7", "--no-progress"]


def spec_from_cli(extra=()):
    """The definition ``spiralctl sweep`` runs for ARGV (and `extra`): its options, parsed
    by the command's parser, given to the library's sweep_spec."""
    from spiralctl.aircraft.aircraft_file import load_aircraft

    a = cli.build_parser().parse_args(ARGV + ["--out", "unused", *extra])
    return sweep_spec(load_aircraft(a.aircraft), a.V or [35.0], a.phi, a.gamma, T=a.T,
                      criterion=a.criterion, monte_carlo=a.monte_carlo, perturb=a.perturb,
                      seed=a.seed, chunk_size=a.chunk_size)


def parts(out):
    """{part file name: bytes} of a sweep directory."""
    return {p.name: p.read_bytes() for p in sorted((Path(out) / "parts").glob("part-*.csv"))}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The CLI sweep run in-process: (spec, output directory)."""
    spec = spec_from_cli()
    out = tmp_path_factory.mktemp("ref") / "sweep"
    info = run_sweep(spec, out)
    assert info["chunks_run"] == spec.n_chunks == 9
    return spec, out


def test_reference_is_complete_and_mixes_variants(reference):
    spec, out = reference
    res = load(out)
    assert res.complete and np.array_equal(res.cell, np.arange(spec.n_cells))
    # a chunk holding cells of both variants (cells 28..34)
    import csv

    with open(Path(out) / "parts" / "part-000004.csv") as fh:
        assert {r["variant"] for r in csv.DictReader(fh)} == {"0", "1"}
    # the two aircraft differ, and so do some verdicts or numbers
    a, b = (res.variant == 0), (res.variant == 1)
    assert not np.array_equal(res.t_recovery[a], res.t_recovery[b], equal_nan=True)


def test_process_pool_equals_in_process(reference, tmp_path):
    spec, out = reference
    run_sweep(spec, tmp_path / "pool", workers=2)
    assert parts(tmp_path / "pool") == parts(out)


@pytest.mark.slow
def test_dask_local_cluster_equals_in_process_and_survives_a_killed_worker(reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    spec, out = reference
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        assert addr.startswith("tcp://127.0.0.1:")
        run_sweep(spec, tmp_path / "dask", scheduler=addr)
        assert parts(tmp_path / "dask") == parts(out)

        # map --scheduler: the same table as in-process, through the library and the CLI
        grid = dict(V=35.0, phi=spec.phi, gamma=spec.gamma, T=5.0, chunk_size=7)
        local = recovery_map(spec.aircraft, **grid)
        remote = recovery_map(spec.aircraft, **grid, scheduler=addr)
        for k, col in local.columns(degrees=False).items():
            assert np.array_equal(col, remote.columns(degrees=False)[k],
                                  equal_nan=col.dtype.kind == "f"), k
        argv = [sys.executable, "-m", "spiralctl", "map", "--phi", "10:60:10", "--gamma",
                "-20:0:5", "--T", "5", "--no-progress"]
        for name, extra in (("here.csv", []), ("there.csv", ["--scheduler", addr])):
            r = subprocess.run(argv + extra + ["--out", str(tmp_path / name)],
                               capture_output=True, text=True, timeout=300)
            assert r.returncode == 0, r.stderr
        assert (tmp_path / "here.csv").read_bytes() == (tmp_path / "there.csv").read_bytes()

        # Kill (SIGKILL) a worker that is running a chunk, once the first part is
        # written; the scheduler must run that chunk again elsewhere.
        with distributed.Client(addr) as spy:
            pids = spy.run(os.getpid)
            killed = []

            def progress(n):
                if killed:
                    return
                busy = {w: ks for w, ks in spy.processing().items() if ks}
                if busy:
                    w = next(iter(busy))
                    os.kill(pids[w], signal.SIGKILL)
                    killed.append((w, busy[w]))

            run_sweep(spec, tmp_path / "killed", scheduler=addr, progress=progress)
        assert killed, "no worker was busy when the first chunk finished"
        assert any(str(k).startswith("spiralctl-chunk-") for k in killed[0][1])
        assert parts(tmp_path / "killed") == parts(out)
        assert load(tmp_path / "killed").complete


@pytest.mark.slow
def test_cli_killed_midway_then_resumed(reference, tmp_path):
    spec, ref_out = reference
    out = tmp_path / "sweep"
    cmd = [sys.executable, "-m", "spiralctl", *ARGV, "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if len(list((out / "parts").glob("part-*.csv"))) >= 2:
                break
            time.sleep(0.02)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    done = parts(out)
    assert 2 <= len(done) < spec.n_chunks, len(done)
    before = {p: (out / "parts" / p).stat().st_mtime_ns for p in done}

    # the same directory without --resume is refused
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 2 and "pass --resume" in r.stderr

    r = subprocess.run(cmd + ["--resume"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert f"{spec.n_chunks - len(done)} run" in r.stdout
    assert f"{len(done)} already done" in r.stdout
    # the finished parts were not rewritten, and no temporary file is left
    assert {p: (out / "parts" / p).stat().st_mtime_ns for p in done} == before
    assert not list((out / "parts").glob(".tmp-*"))
    res = load(out)  # raises if a cell appears twice
    assert np.array_equal(res.cell, np.arange(spec.n_cells))
    assert parts(out) == parts(ref_out)  # a fresh run, byte for byte


def test_resume_of_finished_sweep_runs_nothing(reference):
    spec, out = reference
    before = parts(out)
    info = run_sweep(spec, out, resume=True)
    assert info["chunks_run"] == 0 and info["chunks_skipped"] == spec.n_chunks
    assert parts(out) == before


def test_resume_of_a_different_sweep_is_refused(reference):
    spec, out = reference
    with pytest.raises(InputError, match="pass --resume"):
        run_sweep(spec, out)
    other = spec_from_cli(["--chunk-size", "5"])
    with pytest.raises(InputError, match=r"different sweep \(it differs in chunk_size"):
        run_sweep(other, out, resume=True)
    other = spec_from_cli(["--seed", "8"])
    with pytest.raises(InputError, match=r"different sweep \(it differs in variants\)"):
        run_sweep(other, out, resume=True)


def test_nominal_cells_do_not_depend_on_chunking(ac, tmp_path):
    """A cell's verdict is the map's, whatever chunk it falls in."""
    phi, gam = np.radians([15.0, 35.0, 45.0, 55.0]), np.radians([-15.0, -5.0, 0.0])
    m = recovery_map(ac, 35.0, phi, gam, T=4.0)
    spec = SweepSpec(ac, [35.0], phi, gam, criterion={"T": 4.0}, chunk_size=5)
    run_sweep(spec, tmp_path / "s")
    res = load(tmp_path / "s")
    assert list(res.classification) == list(m.classification)
    for f in ("t_recovery", "height_lost"):  # stored exactly (17 digits)
        assert np.array_equal(getattr(res, f), getattr(m, f), equal_nan=True), f
    for f in ("phi", "gamma", "step", "gamma_min", "stall_step"):  # via degrees: 1 ulp
        np.testing.assert_allclose(getattr(res, f), getattr(m, f), rtol=1e-15, atol=1e-15)


# -- variants -------------------------------------------------------------------

def test_monte_carlo_reproducible_from_seed(ac):
    a = variants_monte_carlo(ac, 5, 0.2, seed=11)
    assert a == variants_monte_carlo(ac, 5, 0.2, seed=11)
    assert a != variants_monte_carlo(ac, 5, 0.2, seed=12)
    assert a[:3] == variants_monte_carlo(ac, 3, 0.2, seed=11)  # draws in variant order
    for v in a:
        for name, coeffs in v.overrides:
            base = ac.aero[name]
            if all(c == 0 for c in base):
                assert all(c == 0 for c in coeffs)
                continue
            # one factor per derivative, in [1 - p, 1 + p], on every coefficient
            f = [c / b for c, b in zip(coeffs, base) if b != 0]
            assert max(f) - min(f) < 1e-12 and 0.8 <= f[0] <= 1.2
    zero = variants_monte_carlo(ac, 2, 0.0, seed=1)
    assert all(v.apply(ac).param_vector().tolist() == ac.param_vector().tolist() for v in zero)
    assert spec_from_cli().manifest()["sha256"] == spec_from_cli().manifest()["sha256"]


def test_vary_sets_the_constant_term_and_keeps_the_rest(ac):
    vs = variants_vary(ac, "Clr", [0.1, 0.2])
    for v, x in zip(vs, (0.1, 0.2)):
        assert v.apply(ac).aero["Clr"] == (x,) + tuple(ac.aero["Clr"][1:])
        assert v.apply(ac).aero["Cnb"] == ac.aero["Cnb"]
    with pytest.raises(InputError, match="unknown derivative 'Cxx'"):
        variants_vary(ac, "Cxx", [1.0])


@pytest.mark.parametrize("n,p,msg", [(0, 0.2, "must be an integer >= 1"),
                                     (3, 1.0, r"must be in \[0, 1\)"),
                                     (3, -0.1, r"must be in \[0, 1\)"),
                                     (3, math.nan, r"must be in \[0, 1\)")])
def test_monte_carlo_refuses_bad_input(ac, n, p, msg):
    with pytest.raises(InputError, match=msg):
        variants_monte_carlo(ac, n, p, seed=0)


def test_family_slope_only_where_every_member_has_a_boundary(tmp_path, capsys):
    """At gamma0 = -1 deg the boundary leaves the grid for Cnb 0.085 and 0.09
    while Cnb 0.075 and 0.08 have it at 55 deg: no slope there (a fit over the
    members that have one would read 0), elsewhere the least-squares one."""
    import json

    from spiralctl.cli import main

    code = main(["sweep", "--V", "35", "--phi", "0:70:5", "--gamma", "-5:-1:4", "--vary",
                 "Cnb=0.075:0.09:0.005", "--out", str(tmp_path / "s"), "--json",
                 "--no-progress"])
    assert code == 0
    b = json.loads(capsys.readouterr().out)["boundary"][0]
    assert b["gamma0_deg"] == [-5.0, -1.0]
    ph = [b["phi_b_deg"][f"Cnb={c}"] for c in ("0.075", "0.08", "0.085", "0.09")]
    assert [p[1] for p in ph] == [55.0, 55.0, None, None]
    assert b["slope_deg_per_unit"]["Cnb"][1] is None
    y = np.array([p[0] for p in ph])
    assert np.all(np.isfinite(y))
    assert b["slope_deg_per_unit"]["Cnb"][0] == pytest.approx(
        np.polyfit([0.075, 0.08, 0.085, 0.09], y, 1)[0], rel=1e-9, abs=1e-9)


def test_cli_sweep_summary_and_plot(tmp_path):
    out, png = tmp_path / "s", tmp_path / "f.png"
    r = subprocess.run([sys.executable, "-m", "spiralctl", "sweep", "--phi", "30:50:10",
                        "--gamma", "-10:0:10", "--T", "4", "--vary", "Cnb=0.04:0.09:0.05",
                        "--out", str(out), "--plot", str(png), "--no-progress"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "3 variant(s) x 6 cells = 18 cells" in r.stdout
    assert "d phi_b/d Cnb" in r.stdout and "Cnb=0.09" in r.stdout
    assert png.stat().st_size > 10_000
    assert load(out).complete
