"""Figures: what is drawn sits where the tables say, and the axes say what they show."""

import math

import numpy as np
import pytest

from spiralctl.aircraft.aircraft_file import default_aircraft
from spiralctl.analysis.simulate import simulate
from spiralctl.maps.recovery import grid, recovery_map
from spiralctl.model.trim import trim
from spiralctl.plotting import plotting


@pytest.fixture(scope="module")
def ac():
    return default_aircraft()


def test_staircase_passes_through_the_points():
    x, y = plotting._staircase(np.array([3.0, 5.0, np.nan]), np.array([-2.0, -1.0, 0.0]), 1.0)
    assert x.tolist()[:4] == [3.0, 3.0, 5.0, 5.0]
    assert y.tolist()[:4] == [-2.5, -1.5, -1.5, -0.5]
    assert np.isnan(x[4:]).all()


def test_sweep_family_markers_are_the_tabulated_boundary(ac, tmp_path):
    from spiralctl.sweep.executors import run_sweep
    from spiralctl.sweep.store import boundary, load
    from spiralctl.sweep.variants import SweepSpec, Variant, variants_vary

    variants = [Variant("nominal")] + variants_vary(ac, "Cnb", [0.05, 0.08])
    spec = SweepSpec(ac, np.array([35.0]), np.radians(grid(0, 60, 10)),
                     np.radians(grid(-20, 0, 10)), variants=variants, criterion={"T": 5.0})
    run_sweep(spec, tmp_path / "s")
    res = load(tmp_path / "s")
    fig = plotting.sweep_family_figure(res)
    ax = fig.axes[0]
    marked = [ln for ln in ax.lines if ln.get_marker() not in ("None", None, "")]
    assert len(marked) == 2  # one per value of Cnb, nominal is not a family member
    for ln, i in zip(marked, (1, 2)):
        g, pb = boundary(res, i)
        np.testing.assert_array_equal(ln.get_xdata(), np.degrees(pb))  # no half-cell shift
        np.testing.assert_array_equal(ln.get_ydata(), np.degrees(g))
    widths = [ln.get_linewidth() for ln in ax.lines if ln not in marked]
    assert widths == sorted(widths, reverse=True) and widths[0] > widths[-1]  # widest first
    plotting.plt.close(fig)


def test_map_boundary_is_the_left_cell_edge_and_says_so(ac):
    tab = recovery_map(ac, np.array([30.0, 35.0]), np.radians(grid(0, 60, 10)),
                       np.radians(grid(-20, 0, 10)), T=5.0)
    fig = plotting.map_figure(tab)
    ax = fig.axes[0]
    lines = [ln for ln in ax.lines if "boundary" in str(ln.get_label())]
    assert len(lines) == 2
    assert lines[0].get_color() != lines[1].get_color()
    assert lines[0].get_linestyle() != lines[1].get_linestyle()
    x = lines[0].get_xdata()
    finite = x[np.isfinite(x)]
    assert finite.size and np.allclose((finite + 5.0) % 10.0, 0.0)  # edges: phi_b - 10/2
    (leg,) = fig.legends
    assert "left edge" in leg.get_title().get_text()
    plotting.plt.close(fig)


def test_recovery_figure_3d_axes_to_scale_and_labelled(ac):
    turn = trim(ac, 35.0, math.radians(40), math.radians(-11.5))
    r = simulate(turn, math.radians(-5), 8.0)
    fig = plotting.recovery_figure([r], ["elevator only"], alpha_stall=ac.alpha_stall)
    ax3 = fig.axes[-1]
    assert ax3.get_zlabel() == "height from start [m]"
    n, e, h = r.position
    span = np.array([np.ptp(e), np.ptp(n), np.ptp(h)])
    box = np.asarray(ax3.get_box_aspect())
    np.testing.assert_allclose(box / box.max(), span / span.max(), rtol=1e-6)  # one scale
    texts = [t.get_text() for t in fig.axes[2].texts]
    assert any("stall" in t for t in texts)
    plotting.plt.close(fig)


def test_figures_8_and_9_are_separate_and_page_wide(ac):
    from spiralctl.analysis.linear import compare_linear

    turn = trim(ac, 35.0, math.radians(40), math.radians(-11.5))
    cmp = compare_linear(turn, math.radians(-5), 6.0)
    for which, no in (("turn", 8), ("qe", 9)):
        fig = plotting.linear_comparison_figure(cmp, which)
        assert fig.get_size_inches()[0] <= 10.0 and len(fig.axes) == 8
        assert f"Fig. {no}" in fig.subfigs[0].get_suptitle()
        plotting.plt.close(fig)
    assert plotting.DPI >= 150


def test_horizon_figure_says_where_a_horizon_has_no_boundary():
    """A horizon with no boundary at some gamma0 (every bank recovers there) says so
    in its legend, instead of a line that just stops."""
    import numpy as np

    from spiralctl.plotting.plotting import horizon_figure

    g = np.radians(np.arange(-25.0, 0.0, 1.0))
    pb = np.radians(np.linspace(20.0, 50.0, g.size))
    cut = pb.copy()
    cut[-1] = np.nan
    fig = horizon_figure({20.0: (g, pb), 40.0: (g, cut)}, 35.0)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["T = 20 s", "T = 40 s (no boundary at gamma0 = -1 deg)"]


def _boxes_apart(fig):
    """The window extents of the axes, the figure legends and the figure texts
    (the caption; the title is above the layout) after a draw: inside the figure,
    and no legend or caption overlapping anything else. Returns the three lists."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    axes = [a.get_tightbbox(r) for a in fig.axes if a.get_visible()]
    legends = [lg.get_window_extent(r) for lg in fig.legends]
    texts = [t.get_window_extent(r) for t in fig.texts
             if t.get_text() and t is not fig._suptitle]
    W, H = fig.bbox.width, fig.bbox.height
    for b in axes + legends + texts:
        assert b.x0 >= -1 and b.y0 >= -1 and b.x1 <= W + 1 and b.y1 <= H + 1
    for b in legends + texts:
        assert sum(b.overlaps(o) for o in axes + legends + texts) == 1  # itself only
    return axes, legends, texts


def test_legend_and_caption_sit_under_the_panels_apart():
    """The wide figures' legend and wrapped caption: below every panel, apart from
    each other and from the panels, inside the figure, whatever its width."""
    from matplotlib.patches import Patch

    for w, n in ((9.0, 2), (13.6, 4)):
        fig, axes = plotting.plt.subplots(2, n, figsize=(w, 6), layout="constrained")
        for a in axes.flat:
            a.pcolormesh(np.arange(5.0)[None, :] * np.ones((4, 1)))
            a.set_xlabel("initial bank angle [deg]")
        fig.suptitle("a title")
        handles = [Patch(facecolor=c, label=f"class {c}") for c in ("red", "grey", "blue")]
        plotting._legend_and_caption(fig, handles, "A caption long enough to wrap. " * 12,
                                     ncol=3)
        axes_boxes, (leg,), (cap,) = _boxes_apart(fig)
        assert "\n" in fig.texts[-1].get_text()  # wrapped to the width
        assert cap.y1 <= leg.y0 + 1  # the caption under the legend
        assert leg.y1 <= min(b.y0 for b in axes_boxes) + 1  # both under the panels
        plotting.plt.close(fig)


def test_handling_qualities_figure_is_page_sized_and_apart(ac):
    from spiralctl.analysis.hq import assess_grid

    g = assess_grid(ac, [30.0, 40.0, 50.0], np.radians([-30.0, 0.0, 30.0]))
    fig = plotting.hq_figure(g)
    assert fig.get_size_inches()[0] * plotting.DPI < 2 * 1200  # not halved on the page
    _boxes_apart(fig)
    plotting.plt.close(fig)


def test_figures_of_several_speeds_wrap_at_two_panels_a_row(ac):
    """Three speeds: two rows of at most two panels, not one row three panels wide."""
    tab = recovery_map(ac, np.array([30.0, 35.0, 40.0]), np.radians(grid(0, 60, 20)),
                       np.radians(grid(-20, 0, 10)), T=5.0, criterion="sustained")
    for fig in (plotting.metric_map_figure(tab, "height_lost"), plotting.criteria_figure(tab)):
        panels = [a for a in fig.axes if a.get_title().startswith("V = ")]
        assert [a.get_title().split(" m/s")[0] for a in panels] == ["V = 30", "V = 35",
                                                                     "V = 40"]
        assert fig.get_size_inches()[0] <= 14.0
        rows = {round(a.get_position().y0, 3) for a in panels}
        assert len(rows) == 2
        plotting.plt.close(fig)
