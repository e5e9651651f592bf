"""spiralctl reproduce: the registry, the index, the figures it writes."""

import html
import math
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from spiralctl import cli
from spiralctl.model.trim import trim
from spiralctl.reproduce import reproduce as rp


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links = []

    def handle_starttag(self, tag, attrs):
        for k, v in attrs:
            if k in ("src", "href") and v and not v.startswith("#"):
                self.links.append(v)


def _links(index: Path):
    p = _Links()
    p.feed(index.read_text(encoding="utf-8"))
    return p.links


#: Smaller grids and samples for the test run: every producer, every file, every
#: caption and link is exercised; the full-size numbers are those of
#: ``spiralctl reproduce`` itself.
SMALL = {"MAP_PHI_DEG": (0.0, 70.0, 5.0), "MAP_GAMMA_DEG": (-25.0, 0.0, 2.5),
         "STUDY_READINGS": 3, "DELAY_TAUS": (0.0, 2.0), "DELAY_PHI_DEG": (0.0, 70.0, 10.0),
         "DELAY_GAMMA_DEG": (-25.0, 0.0, 5.0), "HORIZONS": (10.0, 40.0),
         "HORIZON_GAMMA_DEG": (-25.0, 0.0, 5.0)}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    for k, v in SMALL.items():
        assert hasattr(rp, k), k
        mp.setattr(rp, k, v)
    rp._MAP_CACHE.clear()
    try:
        yield rp.reproduce(tmp_path_factory.mktemp("paper"), progress=False)
    finally:
        mp.undo()
        rp._MAP_CACHE.clear()


@pytest.mark.slow
def test_index_references_only_files_that_exist(report):
    links = _links(report.index)
    assert links, "the index shows nothing"
    out = report.outdir.resolve()
    for href in links:
        f = (report.outdir / href).resolve()
        assert f.is_file(), f"index.html references missing {href}"
        assert out in f.parents, f"{href} is outside the output folder"


@pytest.mark.slow
def test_every_produced_file_is_nonempty_and_shown(report):
    links = {(report.outdir / h).resolve() for h in _links(report.index)}
    assert report.files
    for f in report.files:
        assert f.stat().st_size > 0, f
        assert f.resolve() in links, f"{f.name} written but not in the index"
        if f.suffix == ".png":
            assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_each_producer_is_produced_or_skipped_never_failed(report):
    assert [o.producer for o in report.outcomes] == rp.REGISTRY
    assert not report.failed, [o.error for o in report.failed]
    for o in report.outcomes:
        assert bool(o.files) != bool(o.skipped), o.producer.name
        if o.skipped:
            assert o.skipped in report.index.read_text(encoding="utf-8")
    done = {o.producer.name for o in report.outcomes if o.files}
    # What the core can make must be there.
    assert {"fig2_flight_path", "fig3_flow_of_events", "fig4_spiral_dive", "fig5_recovery",
            "cs_speed_bank"} <= done


@pytest.mark.slow
def test_every_figure_has_its_own_caption(report):
    """Each PNG sits in a <figure> with a caption that says what it shows (not the title)."""
    text = report.index.read_text(encoding="utf-8")
    for o in report.outcomes:
        for f in o.files:
            if f.suffix == ".png":
                cap = o.producer.captions.get(f.name)
                assert cap and cap != o.producer.title and len(cap) > 60, f.name
                assert f"<a href='{f.name}'><img src='{f.name}'" in text  # full size a click away
                note = html.escape(" (The page shows it reduced: select the figure for its "
                                   "full size.)")
                wide = rp._png_width(f) >= 2 * rp._PAGE_PX
                assert f"<figcaption>{html.escape(cap)}{note if wide else ''}</figcaption>" in text


@pytest.mark.slow
def test_wide_tables_scroll_and_the_cs_table_has_no_empty_cell(report):
    text = report.index.read_text(encoding="utf-8")
    assert text.count("<table>") == text.count("<div class='table-wrap'><table>") > 0
    rows = (report.outdir / "cs_speed_bank.csv").read_text().splitlines()[1:]
    cells = [c for r in rows for c in r.split(",")[1:]]
    assert cells and all(cells), "an empty cell in the Cs table"
    assert any(c == "stall" for c in cells)


def test_unimportable_module_is_skipped_and_failure_is_reported(tmp_path):
    def boom(outdir, aircraft):
        raise RuntimeError("kaput")

    never = rp.Producer("later", "Figure 99: later", boom, requires=("spiralctl._not_here",),
                        source="a module that does not exist")
    bad = rp.Producer("bad", "Figure 98: bad", boom)
    planned = rp.Producer("planned", "Figure 97: planned", None)
    rep = rp.reproduce(tmp_path, producers=[never, bad, planned], progress=False)
    skipped, failed, plan = rep.outcomes
    assert skipped.skipped and "spiralctl._not_here" in skipped.skipped and not skipped.error
    assert failed.error == "RuntimeError: kaput"
    assert plan.skipped.startswith("planned")
    text = rep.index.read_text(encoding="utf-8")
    assert "FAILED: RuntimeError: kaput" in text and "Figure 99: later" in text


def test_speed_free_producers_skip_an_aircraft_without_drag(tmp_path, ac):
    """An aircraft without a drag model cannot fly the speed-free model: its
    producers are skipped, saying why, and the others run (nothing fails)."""
    import dataclasses

    def wrote(outdir, aircraft):
        (outdir / "x.csv").write_text("a\n1\n")
        return [outdir / "x.csv"]

    nodrag = dataclasses.replace(ac, drag=None, name="No-drag test aircraft")
    free = [p for p in rp.REGISTRY if p.needs_drag]
    assert {p.name for p in free} == {"speed_free_fig4_fig5", "recovery_law_speed_free",
                                      "maps_both_models"}
    other = rp.Producer("other", "Figure 96: other", wrote)
    rep = rp.reproduce(tmp_path, aircraft=nodrag, producers=free + [other], progress=False)
    assert not rep.failed
    for o in rep.outcomes[:-1]:
        assert "needs a drag model, and No-drag test aircraft has none" in o.skipped
    assert rep.outcomes[-1].files and not rep.outcomes[-1].skipped
    assert rep.index.read_text(encoding="utf-8").count("needs a drag model") >= len(free)


def test_cli_reports_failure_in_one_line(tmp_path, monkeypatch, capsys):
    def boom(outdir, aircraft):
        raise RuntimeError("kaput")

    monkeypatch.setattr(rp, "REGISTRY", [rp.Producer("bad", "Figure 98: bad", boom)])
    from spiralctl.maps import kernel

    monkeypatch.setattr(kernel, "prepare", lambda *a, **k: None)  # (it flies no map)
    assert cli.main(["reproduce", "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["spiralctl: error: bad failed: RuntimeError: kaput"]
    assert (tmp_path / "o" / "index.html").is_file()


def test_cli_refuses_an_out_that_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert cli.main(["reproduce", "--out", str(f), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a directory" in err[0]


def test_cs_grid_mirror_symmetric_in_bank_and_matches_scalar_trim(ac):
    V = [30.0, 35.0, 45.0]
    ph = np.radians([-40.0, -20.0, 0.0, 20.0, 40.0])
    g = rp.spiral_coefficient_grid(ac, V, ph, math.radians(-5))
    # Mirror symmetry: Cs depends on alpha only, alpha is even in bank.
    np.testing.assert_allclose(g.Cs, g.Cs[::-1], rtol=1e-9, equal_nan=True)
    t = trim(ac, 35.0, math.radians(40), math.radians(-5))
    assert g.Cs[-1, 1] == pytest.approx(t.Cs, rel=1e-9)


def test_cs_negative_and_more_negative_at_lower_speed(ac):
    # Paper Sec. IV: Cs < 0, more negative at lower speed (and larger bank).
    g = rp.spiral_coefficient_grid(ac, np.arange(30.0, 52.0, 2.0), np.radians([0, 20, 40]),
                                   math.radians(-5))
    assert np.all(np.isfinite(g.Cs[:, 2:]))
    fin = np.isfinite(g.Cs)
    assert np.all(g.Cs[fin] < 0)
    for row in g.Cs:
        r = row[np.isfinite(row)]
        assert np.all(np.diff(r) > 0)
    assert np.all(np.diff(g.Cs[:, -1]) < 0)  # larger bank, more negative


def test_cs_grid_blanks_stalled_trims(ac):
    g = rp.spiral_coefficient_grid(ac, [24.0, 40.0], [0.0], 0.0)
    # Below the 1-g stall speed no level-ish glide exists under alpha_stall.
    assert ac.stall_speed() > 24.0
    assert np.isnan(g.Cs[0, 0]) and np.isfinite(g.Cs[0, 1])


def test_event_phases_fast_then_slow(fig4):
    from spiralctl.analysis.simulate import simulate

    r = simulate(fig4, math.radians(-5), 20.0)
    t_a, t_c = rp.event_phases(r)
    # Phase A (alpha, q) is fast, about 1 s in the paper; gamma first rises,
    # then falls: its maximum comes after phase A and well before the end.
    assert 0.2 < t_a < 2.0
    assert t_a < t_c < 10.0
    assert r.gamma[np.searchsorted(r.t, t_c)] > r.gamma[0]


def test_png_width_is_read_from_the_header(tmp_path):
    """The index tells a figure shown reduced from its PNG header's width."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(3.0, 2.0), dpi=100)
    fig.savefig(tmp_path / "f.png", dpi=100)
    plt.close(fig)
    assert rp._png_width(tmp_path / "f.png") == 300
    (tmp_path / "x.png").write_bytes(b"not a png at all, but long enough")
    assert rp._png_width(tmp_path / "x.png") == 0
    assert rp._png_width(tmp_path / "missing.png") == 0
