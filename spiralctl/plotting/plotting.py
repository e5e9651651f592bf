"""Figures. The only module of spiralctl that imports matplotlib.

Degrees on every axis (radians inside the package), each axis labelled with
its unit, each title naming the paper figure it reproduces.
"""

from __future__ import annotations

import functools
import math
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["plot_response", "response_figure", "verdict_text", "save",
           "linear_comparison_figure", "plot_linear_comparison", "map_figure", "plot_map",
           "flight_path_figure", "events_figure", "spiral_coefficient_figure",
           "eigenvalue_figure", "crosscheck_figure", "plot_crosscheck",
           "model_comparison_figure", "fleet_figure", "plot_fleet", "STYLE"]

DEG = 180 / math.pi

#: The one style of every figure of the package (sizes in points): the same
#: fonts in every figure, whatever its size, since all are written at one dpi.
STYLE = {
    "font.size": 10.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 10.0,
    "xtick.labelsize": 9.0,
    "ytick.labelsize": 9.0,
    "legend.fontsize": 9.0,
    "legend.title_fontsize": 9.0,
    "figure.titlesize": 12.0,
    "figure.labelsize": 10.0,
}
#: Text inside a figure: the notes, captions and annotations (as the legends),
#: and (CELL_SIZE) the values written in the cells of the handling-qualities maps.
NOTE_SIZE = STYLE["legend.fontsize"]
CELL_SIZE = 8.5


def _styled(make):
    """`make` (a function returning a figure) drawn in :data:`STYLE`; its axes keep
    the style's tick sizes for the ticks matplotlib creates when it draws them."""

    @functools.wraps(make)
    def styled(*args, **kw):
        with plt.rc_context(STYLE):
            fig = make(*args, **kw)
            for ax in fig.axes:
                ax.tick_params(labelsize=STYLE["xtick.labelsize"])
        return fig

    return styled

#: (label, unit, getter) of the eight panels of paper Figs. 4-5.
_PANELS = (
    ("alpha", "deg", lambda r: r.alpha * DEG),
    ("q", "deg/s", lambda r: r.q * DEG),
    ("beta", "deg", lambda r: r.beta * DEG),
    ("p", "deg/s", lambda r: r.p * DEG),
    ("r", "deg/s", lambda r: r.r * DEG),
    ("phi", "deg", lambda r: r.phi * DEG),
    ("theta", "deg", lambda r: r.theta * DEG),
    ("gamma", "deg", lambda r: r.gamma * DEG),
)
_GREEK = {"alpha": r"$\alpha$", "beta": r"$\beta$", "phi": r"$\phi$", "theta": r"$\theta$",
          "gamma": r"$\gamma$", "p": "$p$", "q": "$q$", "r": "$r$"}


def verdict_text(resp) -> str:
    """One line saying what a response did by both criteria, with the heights lost."""
    hl, ht = resp.height_lost, resp.height_lost_total
    if resp.recovered and resp.sustained:
        v = f"recovered at t* = {resp.t_recovery:.2f} s (Eq. 21) and sustained"
    elif resp.recovered and resp.dives_after_recovery:
        gmin = resp.gamma[resp.t >= resp.t_recovery].min() * DEG
        v = (f"meets Eq. (21) at t* = {resp.t_recovery:.2f} s, then dives to gamma = "
             f"{gmin:.1f} deg: not a sustained recovery")
    elif resp.recovered:
        v = f"recovered at t* = {resp.t_recovery:.2f} s (Eq. 21), not sustained"
    else:
        v = "not recovered (Eq. 21)"
    if resp.t_recovery is not None:
        return f"{v}\nheight lost {hl:.1f} m to t*, {ht:.1f} m over the run"
    return f"{v}\nheight lost {ht:.1f} m over the run"


_STEADY = {"alpha": 0, "beta": 1, "p": 2, "q": 3, "r": 4, "phi": 5, "theta": 6}


@_styled
def response_figure(responses, labels=None, title=None, styles=None, steady=None):
    """Time histories like paper Figs. 4-5: alpha, q, beta, p, r, phi, theta, gamma.

    Each response's t* (Eq. 21) is marked on every panel by a dotted
    vertical line, and the title says what the response did by both
    criteria (:mod:`spiralctl.analysis.criteria`), with the height lost to t* and
    over the whole run.

    Parameters
    ----------
    responses : Response or list of Response
        Overlaid on the same axes (e.g. nonlinear and linear models).
    labels : list of str, optional
        Legend entries.
    title : str, optional
        Figure title; a default names the condition, the verdicts and paper
        Figs. 4-5.
    styles : list of dict, optional
        Keyword arguments for each response's lines.
    steady : spiralctl.model.trim.SteadyState, optional
        The post-pull equilibrium, drawn as a dashed asymptote on each panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(responses, (list, tuple)):
        responses = [responses]
    labels = labels or [None] * len(responses)
    styles = styles or [{}] * len(responses)
    fig, axes = plt.subplots(4, 2, figsize=(10, 10), sharex=True, layout="constrained")
    for ax, (name, unit, get) in zip(axes.flat, _PANELS):
        for k, (resp, lab, sty) in enumerate(zip(responses, labels, styles)):
            line, = ax.plot(resp.t, get(resp), label=lab, **sty)
            tr = getattr(resp, "t_recovery", None)
            if tr is not None:
                ax.axvline(tr, color=line.get_color(), ls=":", lw=1.2,
                           label="t* (Eq. 21)" if (name == "alpha" and k == 0) else None)
        if steady is not None:
            val = (steady.gamma if name == "gamma" else steady.x[_STEADY[name]]) * DEG
            ax.axhline(val, color="k", ls="--", lw=0.9,
                       label="post-pull equilibrium" if name == "alpha" else None)
        if name == "gamma":
            ax.axhline(0.0, color="0.5", lw=0.6)
            g0 = responses[0].turn.gamma * DEG
            ax.axhline(g0, color="tab:red", ls="-.", lw=0.9)
            ax.annotate(r"$\gamma_0$", (0.99, g0), xycoords=("axes fraction", "data"),
                        ha="right", va="bottom", color="tab:red", fontsize=NOTE_SIZE)
        ax.set_ylabel(f"{_GREEK[name]} [{unit}]")
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time t [s]")
    if any(labels) or steady is not None or any(
            getattr(r, "t_recovery", None) is not None for r in responses):
        # below the panels, not over a curve
        fig.legend(*axes.flat[0].get_legend_handles_labels(), loc="outside lower center",
                   ncol=4)
    if title is None:
        r0 = responses[0]
        tr = r0.turn
        title = (f"Response to a {r0.d_delta_e * DEG:+.1f} deg elevator step (cf. paper Figs. 4-5)"
                 f"\nV = {tr.V:g} m/s, phi0 = {tr.phi * DEG:g} deg, gamma0 = {tr.gamma * DEG:g} "
                 f"deg: {verdict_text(r0)}")
    fig.suptitle(title)
    return fig


#: Resolution of every PNG written by :func:`save` [dots per inch]. Most
#: figures are 8-10 in wide, so that at the width of a page (about 1200 px) a
#: 10 pt tick label is about 16 px high; those of several panels put at most two
#: to a row (13-16 in); the reaction-time maps take 3 in per delay, and the two
#: linearisations side by side of ``compare-linear --plot`` 20 in. The dpi keeps
#: it sharp.
DPI = 150


def save(fig, path, flag="--plot", dpi=DPI):
    """Write `fig` to `path` (``.png`` added if it has no suffix) and close it.

    Returns the path written; an unwritable path or an unknown format is a
    one-line :class:`spiralctl.io.output.OutputError`.
    """
    from ..io.output import save_figure

    return save_figure(fig, path, flag, dpi=dpi, close=plt.close)


def plot_response(resp, path, **kw):
    """Write :func:`response_figure` of `resp` to `path`."""
    return save(response_figure(resp, **kw), path)


@_styled
def linear_comparison_figure(cmp, which=None):
    """Paper Figs. 8-9: nonlinear vs each linear model.

    Fig. 8: the linear model about the equilibrium gliding turn; Fig. 9:
    about the longitudinal quasi-equilibrium. Panels as in Figs. 4-5
    (alpha, q, beta, p, r, phi, theta, gamma), degrees on the axes; linear
    with triangles, nonlinear with circles, as in the paper.

    Parameters
    ----------
    cmp : spiralctl.analysis.linear.LinearComparison
    which : {"turn", "qe"}, optional
        One figure: ``"turn"`` (Fig. 8) or ``"qe"`` (Fig. 9), 10 in wide;
        default both side by side (20 in wide).

    Returns
    -------
    matplotlib.figure.Figure
    """
    nl = cmp.nonlinear
    tr = nl.turn
    cases = [("turn", cmp.linear_turn, 8, "equilibrium gliding turn"),
             ("qe", cmp.linear_qe, 9, "longitudinal quasi-equilibrium")]
    if which is not None:
        cases = [c for c in cases if c[0] == which]
        if not cases:
            raise ValueError(f"which must be 'turn' or 'qe', got {which!r}")
    fig = plt.figure(figsize=(10 * len(cases), 10.5), layout="constrained")
    subs = fig.subfigures(1, len(cases), squeeze=False)[0]
    every = max(1, len(cmp.t) // 25)
    for sf, (key, lin, fig_no, what) in zip(subs, cases):
        axes = sf.subplots(4, 2, sharex=True)
        for ax, (name, unit, get) in zip(axes.flat, _PANELS):
            ax.plot(nl.t, get(nl), "-o", ms=3.5, markevery=every, color="C0",
                    label="nonlinear equations")
            ax.plot(lin.t, get(lin), "-^", ms=3.5, markevery=every, color="C3",
                    label="linear equations")
            ax.set_ylabel(f"{_GREEK[name]} [{unit}]")
            ax.grid(True, alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("time t [s]")
        sf.legend(*axes.flat[0].get_legend_handles_labels(), loc="outside lower center",
                  ncol=4)  # below the panels, not over a curve
        rms = cmp.rms[key]
        sf.suptitle(f"Fig. {fig_no} of the paper: linearization about the {what}\n"
                    f"{nl.d_delta_e * DEG:+.1f} deg elevator step from V = {tr.V:g} m/s, "
                    f"phi0 = {tr.phi * DEG:g} deg, gamma0 = {tr.gamma * DEG:g} deg\n"
                    f"RMS error 0-{cmp.rms_window:g} s: phi {rms['phi'] * DEG:.2f} deg, "
                    f"gamma {rms['gamma'] * DEG:.2f} deg, p {rms['p'] * DEG:.2f} deg/s")
    return fig


def plot_linear_comparison(cmp, path):
    """Write :func:`linear_comparison_figure` of `cmp` to `path`."""
    return save(linear_comparison_figure(cmp), path)


# -- non-recovery maps (paper Figs. 6-7) ---------------------------------------

#: Colours of the boundaries of the speeds of one map (Fig. 7), in order.
_SPEED_COLOURS = ("k", "#7b3294", "#008837", "#e66101")

#: Colour of each class of :data:`spiralctl.maps.recovery.CLASSES` on the maps.
_MAP_COLOURS = {"recovered": "#d9f0d3", "not_recovered": "#d6604d", "stall_limited": "#f4a582",
                "trim_infeasible": "#bababa", "numerical_fault": "#2166ac",
                "overspeed": "#762a83", "overstress": "#c2a5cf"}


def _boundary_line(phi_deg, gam_deg, nonrec):
    """For each gamma0, the smallest bank phi0 of the non-recovery domain (NaN if none)."""
    out = np.full(gam_deg.size, np.nan)
    for j in range(gam_deg.size):
        hit = np.flatnonzero(nonrec[:, j])
        if hit.size:
            out[j] = phi_deg[hit[0]]
    return out


def _staircase(x, y, dy):
    """A staircase through the points (x_j, y_j): x held constant over each
    cell [y_j - dy/2, y_j + dy/2], steps at the cell edges in y, broken at NaN.

    Drawn through the tabulated values themselves (no half-cell shift in x).
    """
    xs, ys = [], []
    for xj, yj in zip(x, y):
        xs += [xj, xj]
        ys += [yj - dy / 2, yj + dy / 2]
    return np.array(xs, float), np.array(ys, float)


def _grid_step(v):
    v = np.unique(v)
    return float(np.diff(v).min()) if v.size > 1 else 1.0


#: Legend text of the boundary drawn on the maps.
BOUNDARY_LABEL = "boundary of non-recovery"
#: What the drawn boundary is (legend title of the maps).
BOUNDARY_NOTE = ("boundary: left edge of the first not-recovered or stall-limited cell "
                 "at each gamma0 (the recovered / non-recovery edge)")


def _condition_plane(ax):
    """Axes of the (phi0, gamma0) plane of the maps, in degrees."""
    ax.set_xlabel(r"initial bank angle $\phi_0$ [deg]")
    ax.set_ylabel(r"initial flight-path angle $\gamma_0$ [deg]")
    ax.grid(True, alpha=0.3)


@_styled
def map_figure(table, title=None):
    """Classified (phi0, gamma0) map with the non-recovery boundary, as paper Figs. 6-7.

    Parameters
    ----------
    table : spiralctl.maps.recovery.CellTable
        Cells on a V x phi x gamma grid (as :func:`spiralctl.maps.recovery.recovery_map`
        returns). One speed: the classes are shaded and the boundary drawn
        (Fig. 6); several speeds: the boundary of each on one axes, the
        classes of the first speed shaded (Fig. 7).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Notes
    -----
    The non-recovery domain is ``not_recovered`` and ``stall_limited``; the
    boundary is, for each gamma0, the smallest bank at which the domain
    starts (a grid-step staircase).
    """
    from matplotlib.colors import ListedColormap
    from matplotlib import patheffects
    from matplotlib.patches import Patch

    from ..maps.recovery import CLASSES, NON_RECOVERY

    V_all = np.unique(table.V)
    fig, ax = plt.subplots(figsize=(9, 7.5), layout="constrained")
    styles = ("-", "--", ":", "-.")
    for k, V in enumerate(V_all):
        sel = table.V == V
        phi_deg = np.unique(np.round(table.phi[sel] * DEG, 9))
        gam_deg = np.unique(np.round(table.gamma[sel] * DEG, 9))
        codes = np.array([CLASSES.index(c) for c in table.classification[sel]])
        codes = codes.reshape(phi_deg.size, gam_deg.size)
        if k == 0:
            cmap = ListedColormap([_MAP_COLOURS[c] for c in CLASSES])
            dp = np.diff(phi_deg).min() if phi_deg.size > 1 else 1.0
            dg = np.diff(gam_deg).min() if gam_deg.size > 1 else 1.0
            ax.pcolormesh(np.append(phi_deg - dp / 2, phi_deg[-1] + dp / 2),
                          np.append(gam_deg - dg / 2, gam_deg[-1] + dg / 2),
                          codes.T, cmap=cmap, vmin=-0.5, vmax=len(CLASSES) - 0.5,
                          shading="flat")
        nonrec = np.isin(codes, [CLASSES.index(c) for c in NON_RECOVERY])
        b = _boundary_line(phi_deg, gam_deg, nonrec)
        dp, dg = _grid_step(phi_deg), _grid_step(gam_deg)
        # The boundary is a cell edge (the left edge of the first non-recovery
        # cell), so that it separates the shaded classes; several speeds get
        # a colour, a line style and a width each, the wider drawn first, so
        # that where two boundaries coincide both stay visible.
        xs, ys = _staircase(b - dp / 2, gam_deg, dg)
        lw = 3.2 - 1.4 * k / max(1, V_all.size - 1)
        # the other speeds' boundaries cross the first speed's shading: a white halo
        halo = [patheffects.withStroke(linewidth=lw + 2.5, foreground="w")] if k else None
        ax.plot(xs, ys, color=_SPEED_COLOURS[k % len(_SPEED_COLOURS)], ls=styles[k % 4],
                lw=lw, zorder=3 + k, path_effects=halo,
                label=f"{BOUNDARY_LABEL}, V = {V:g} m/s")
    shaded = "" if V_all.size == 1 else f" (V = {V_all[0]:g} m/s)"
    handles = [Patch(facecolor=_MAP_COLOURS[c], edgecolor="0.5",
                     label=c.replace("_", " ") + shaded)
               for c in CLASSES if np.any(table.classification[table.V == V_all[0]] == c)]
    line_h, _ = ax.get_legend_handles_labels()
    # Outside the axes, below: the legend must not hide the map.
    fig.legend(handles=line_h + handles, loc="outside lower center",
               ncol=3, frameon=False, title=BOUNDARY_NOTE)
    _condition_plane(ax)
    if title is None:
        vs = ", ".join(f"{v:g}" for v in V_all)
        fig_no = "Fig. 6" if V_all.size == 1 else "Fig. 7"
        crit = ("Eq. (21)" if getattr(table, "criterion", "eq21") == "eq21"
                else "sustained criterion")
        title = (f"Non-recovery domain by elevator only, {crit} (cf. paper {fig_no})\n"
                 f"V = {vs} m/s, T = {table.T:g} s, "
                 f"alpha_stall = {table.alpha_stall * DEG:g} deg")
    ax.set_title(title)
    return fig


def plot_map(table, path, **kw):
    """Write :func:`map_figure` of `table` to `path`."""
    return save(map_figure(table, **kw), path)


# -- paper Fig. 2: the gliding-turn flight path in 3-D ----------------------

def _hatch_cells(ax, xe, ye, mask, hatch, edgecolor):
    """Hatch the cells of a pcolormesh grid (edges `xe`, `ye`) where mask[i, j]."""
    from matplotlib.patches import Rectangle

    for i, j in zip(*np.nonzero(mask)):
        ax.add_patch(Rectangle((xe[i], ye[j]), xe[i + 1] - xe[i], ye[j + 1] - ye[j],
                               facecolor="none", hatch=hatch, edgecolor=edgecolor, linewidth=0))


def _panels(n, w, h, **kw):
    """A figure of `n` panels of `w` x `h` in, at most two to a row (wider, a page or a
    screen would show its text too small); returns it and the `n` axes."""
    cols = min(n, 2)
    fig, axes = plt.subplots(-(-n // cols), cols, figsize=(w * cols, h * -(-n // cols)),
                             squeeze=False, layout="constrained", **kw)
    flat = list(axes.ravel())
    for a in flat[n:]:
        fig.delaxes(a)
    return fig, flat[:n]


def _legend_and_caption(fig, handles, caption, ncol):
    """Under the panels: the legend (`ncol` columns, centred), then the caption
    (wrapped to the figure's width); the layout keeps room for both."""
    w, h = fig.get_size_inches()
    text = textwrap.fill(caption, int(w * 14))  # about 14 characters per inch, small
    cap_h = 0.17 * (text.count("\n") + 1) + 0.05  # [in]
    leg_h = 0.25 * math.ceil(len(handles) / ncol) + 0.12
    fig.get_layout_engine().set(rect=(0, (cap_h + leg_h) / h, 1, 1 - (cap_h + leg_h) / h))
    fig.text(0.01, 0.005, text, fontsize=NOTE_SIZE, va="bottom", ha="left")
    fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, cap_h / h),
               ncol=ncol)


def _equal_3d(ax, responses):
    """Label the 3-D axes (east, north, height [m]) and draw them to one scale."""
    e = np.concatenate([r.position[1] for r in responses])
    n = np.concatenate([r.position[0] for r in responses])
    h = np.concatenate([r.position[2] for r in responses])
    lo = np.array([e.min(), n.min(), h.min()])
    hi = np.array([e.max(), n.max(), h.max()])
    span = np.maximum(hi - lo, 1.0)
    for lim, a, b in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), lo, hi):
        lim(a, b if b > a else a + 1.0)
    ax.set_box_aspect(tuple(span / span.max()), zoom=0.9)
    from matplotlib.ticker import MaxNLocator

    for axis, name, s in ((ax.xaxis, "east [m]", span[0]), (ax.yaxis, "north [m]", span[1]),
                          (ax.zaxis, "height from start [m]", span[2])):
        # Few ticks on a short (to-scale) axis, so that its labels do not collide.
        axis.set_major_locator(MaxNLocator(max(2, min(6, int(round(6 * s / span.max())) + 1))))
        axis.set_label_text(name)
    ax.xaxis.labelpad = ax.yaxis.labelpad = ax.zaxis.labelpad = 10


@_styled
def flight_path_figure(responses, labels=None, title=None, cylinder_radius=None):
    """The flight path in 3-D (east, north, height), as paper Fig. 2.

    Parameters
    ----------
    responses : Response or list of Response
        Each drawn from its ``position`` (north, east, height up) [m].
    labels : list of str, optional
        Legend entries.
    title : str, optional
        Figure title; the default names paper Fig. 2.
    cylinder_radius : float, optional
        Radius [m] of the vertical cylinder on which the equilibrium gliding
        turn lies, drawn as a wireframe around the first path's turn centre.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(responses, (list, tuple)):
        responses = [responses]
    labels = labels or [None] * len(responses)
    fig = plt.figure(figsize=(9, 8), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    for resp, lab in zip(responses, labels):
        n, e, h = resp.position
        ax.plot(e, n, h, lw=2, label=lab)
        ax.scatter([e[0]], [n[0]], [h[0]], color="k", s=25)
    if cylinder_radius is not None and np.isfinite(cylinder_radius):
        r0 = responses[0]
        tr = r0.turn
        # Turn centre: to the right of the initial velocity for a right turn.
        sgn = 1.0 if tr.psi_dot >= 0 else -1.0
        cn, ce = 0.0, sgn * cylinder_radius
        th = np.linspace(0, 2 * np.pi, 73)
        hmin, hmax = min(np.min(r.position[2]) for r in responses), 0.0
        for hh in np.linspace(hmin, hmax, 5):
            ax.plot(ce + cylinder_radius * np.sin(th), cn + cylinder_radius * np.cos(th),
                    np.full_like(th, hh), color="0.7", lw=0.6)
        for a in th[::12]:
            ax.plot([ce + cylinder_radius * np.sin(a)] * 2, [cn + cylinder_radius * np.cos(a)] * 2,
                    [hmin, hmax], color="0.7", lw=0.6)
    _equal_3d(ax, responses)
    if any(labels):
        ax.legend(loc="upper left")
    if title is None:
        tr = responses[0].turn
        title = (f"Paper Fig. 2: gliding-turn flight path\nV = {tr.V:g} m/s, "
                 f"phi0 = {tr.phi * DEG:g} deg, gamma0 = {tr.gamma * DEG:g} deg")
    ax.set_title(title)
    return fig


# -- paper Fig. 3: the flow of events -----------------------------------------

#: Boxes of the block diagram of paper Fig. 3 (text, phase), in causal order.
_EVENTS = (
    ("elevator pull\n" r"$\Delta\delta_e < 0$", None),
    (r"$\alpha\uparrow$, $q\uparrow$" "\n(Sec. III.A)", "A"),
    (r"$C_{l_r}(\alpha)\uparrow$" "\nrolling moment\n" r"$C_{l_\alpha}\Delta\alpha$ (Eqs. 13-14)",
     "B"),
    (r"$p\uparrow\ \to\ \beta\uparrow\ \to\ r\uparrow$" "\n(Eqs. 15-16)\n"
     r"spiral divergence, $C_s<0$ (Eq. 17)", "B"),
    (r"$\phi\uparrow$ (Eq. 18)" "\n" r"$\theta\downarrow$ (Eq. 19)", "C"),
    (r"$\gamma\downarrow$ (Eq. 20)" "\nspiral dive", "C"),
)
_PHASE_COLOURS = {"A": "#c6dbef", "B": "#fdd0a2", "C": "#c7e9c0", None: "#eeeeee"}
_PHASE_NAMES = {"A": "A: fast longitudinal", "B": "B: divergent lateral",
                "C": "C: combined kinematic"}


@_styled
def events_figure(resp, t_a, t_c, title=None):
    """The flow of events of the spiral dive, as paper Fig. 3.

    A block diagram of the causal chain of Sec. III of the paper (boxes
    coloured by phase) above the response's time histories grouped by phase,
    with the phase boundaries shaded.

    Parameters
    ----------
    resp : Response
        The spiral-dive response (paper Fig. 4 case).
    t_a : float
        End of phase A, the fast longitudinal motion [s].
    t_c : float
        Start of phase C, where the kinematic response takes gamma down [s].
    title : str, optional
        Figure title; the default names paper Fig. 3.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = plt.figure(figsize=(12, 12), layout="constrained")
    gs = fig.add_gridspec(4, 1, height_ratios=[1.0, 1, 1, 1])
    axd = fig.add_subplot(gs[0])
    axd.set_axis_off()
    axd.set_xlim(0, 1)
    axd.set_ylim(0, 1)
    xs = (0.055, 0.19, 0.36, 0.59, 0.79, 0.935)
    boxes = []
    for (text, ph), x in zip(_EVENTS, xs):
        boxes.append(axd.text(x, 0.5, text, ha="center", va="center",
                              bbox=dict(boxstyle="round,pad=0.45", fc=_PHASE_COLOURS[ph],
                                        ec="0.3")))
    for prev, nxt in zip(boxes[:-1], boxes[1:]):
        axd.annotate("", xy=(0.0, 0.5), xycoords=nxt, xytext=(1.0, 0.5), textcoords=prev,
                     arrowprops=dict(arrowstyle="-|>", lw=1.5, color="0.2",
                                     shrinkA=6, shrinkB=6))
    # The spiral-divergence loop: the yaw rate feeds roll back (Clr > 0).
    axd.annotate("", xy=(0.5, 1.0), xycoords=boxes[2], xytext=(0.5, 1.0), textcoords=boxes[3],
                 arrowprops=dict(arrowstyle="-|>", lw=1.3, color="0.2", shrinkA=6, shrinkB=6,
                                 connectionstyle="arc3,rad=0.35"))
    axd.text(0.475, 0.97, r"$r\uparrow$ adds roll ($C_{l_r} > 0$): the loop diverges",
             ha="center", va="top", fontsize=NOTE_SIZE)
    for ph, x in (("A", xs[1]), ("B", 0.5 * (xs[2] + xs[3])), ("C", 0.5 * (xs[4] + xs[5]))):
        axd.text(x, 0.04, "phase " + _PHASE_NAMES[ph], ha="center",
                 bbox=dict(boxstyle="square,pad=0.3", fc=_PHASE_COLOURS[ph], ec="none"))
    groups = (
        (("alpha", "deg"), ("q", "deg/s")),
        (("beta", "deg"), ("p", "deg/s"), ("r", "deg/s")),
        (("phi", "deg"), ("theta", "deg"), ("gamma", "deg")),
    )
    getters = {name: get for name, _u, get in _PANELS}
    axes = [fig.add_subplot(gs[k + 1]) for k in range(3)]
    tmax = resp.t[-1]
    for ax, grp, ph in zip(axes, groups, ("A", "B", "C")):
        for t0, t1, p2 in ((0, t_a, "A"), (t_a, t_c, "B"), (t_c, tmax, "C")):
            ax.axvspan(t0, t1, color=_PHASE_COLOURS[p2], alpha=0.6, lw=0)
        for name, unit in grp:
            ax.plot(resp.t, getters[name](resp), lw=1.8, label=f"{_GREEK[name]} [{unit}]")
        units = sorted({u for _n, u in grp}, key=len)
        ax.set_ylabel(", ".join(_GREEK[n] for n, _u in grp) + " [" + ", ".join(units) + "]")
        ax.grid(True, alpha=0.3)
        # beside the panel, not over the curves' ends
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  title=_PHASE_NAMES[ph].split(": ")[1] + "\nvariables")
        ax.set_xlim(0, tmax)
    for k, (t_mark, lab) in enumerate(((t_a, f"end of A: t = {t_a:.2f} s"),
                                       (t_c, f"start of C (max gamma): t = {t_c:.2f} s"))):
        axes[0].annotate(lab, xy=(t_mark, 1.0), xycoords=("data", "axes fraction"),
                         xytext=(4, -14 - 16 * k), textcoords="offset points", fontsize=NOTE_SIZE)
    axes[-1].set_xlabel("time t [s]")
    if title is None:
        tr = resp.turn
        title = (f"Paper Fig. 3: flow of events of the spiral dive ({resp.d_delta_e * DEG:+g} deg "
                 f"elevator step, V = {tr.V:g} m/s, phi0 = {tr.phi * DEG:g} deg, "
                 f"gamma0 = {tr.gamma * DEG:g} deg)")
    fig.suptitle(title)
    return fig


# -- Cs over speed and bank (Eq. 17) -----------------------------------------

@_styled
def spiral_coefficient_figure(grid, title=None):
    """The spiral stability coefficient Cs (Eq. 17) of the trim over speed and bank.

    Parameters
    ----------
    grid : spiralctl.reproduce.reproduce.CsGrid
        Cs at the trim angle of attack on a (bank, speed) grid; stalled or
        infeasible trims are NaN and left blank.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 5), layout="constrained")
    for i, ph in enumerate(grid.phi):
        ax1.plot(grid.V, grid.Cs[i], marker="o", ms=3, label=f"phi0 = {ph * DEG:g} deg")
    ax1.axhline(0, color="k", lw=0.8)
    ax1.set_xlabel("speed V [m/s]")
    ax1.set_ylabel("spiral stability coefficient Cs [-]")
    ax1.grid(True, alpha=0.3)
    ax1.set_title("Cs < 0: spiral divergence")
    for i, ph in enumerate(grid.phi):
        ax2.plot(grid.V, grid.alpha[i] * DEG, marker="o", ms=3, label=f"phi0 = {ph * DEG:g} deg")
    ax2.axhline(grid.alpha_stall * DEG, color="r", lw=1, ls="--",
                label=f"alpha_stall = {grid.alpha_stall * DEG:g} deg")
    ax2.set_xlabel("speed V [m/s]")
    ax2.set_ylabel(r"trim angle of attack $\alpha_0$ [deg]")
    ax2.grid(True, alpha=0.3)
    ax2.set_title("Cs depends on V and phi0 through the trim alpha (Clr(alpha))")
    # one legend for both panels, below them (not over a curve)
    fig.legend(*ax2.get_legend_handles_labels(), loc="outside lower center",
               ncol=len(grid.phi) + 1)
    if title is None:
        title = (f"Paper Eq. (17): spiral stability coefficient of the gliding turn, "
                 f"gamma0 = {grid.gamma * DEG:g} deg (blank: stalled or no trim)")
    fig.suptitle(title)
    return fig


# -- sweeps ------------------------------------------------------------------

__all__ += ["sweep_family_figure", "sweep_spread_figure", "plot_sweep"]


def _families(res):
    """{derivative: [(value, variant index), ...]} of the one-derivative variants."""
    fam = {}
    for i, (_label, ov) in enumerate(res.definition.get("variants", [])):
        if len(ov) == 1:
            name, coeffs = ov[0]
            fam.setdefault(name, []).append((float(coeffs[0]), i))
    return {k: sorted(v) for k, v in fam.items()}


_MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "*")


@_styled
def sweep_family_figure(res, title=None):
    """Non-recovery boundary family: one boundary per value of each varied derivative.

    As paper Fig. 7 draws one boundary per speed, this draws one per value of
    the derivative (colour = value), in one panel per derivative varied.

    Parameters
    ----------
    res : spiralctl.sweep.store.SweepResult
        A sweep of one-derivative variants (:func:`spiralctl.sweep.variants.variants_vary`).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib import cm, colors

    from ..sweep.store import boundary

    fam = _families(res)
    if not fam:
        raise ValueError("no one-derivative variants in this sweep")
    Vs = np.unique(res.V)
    fig, axes = _panels(len(fam), 7.5, 6)
    styles = ("-", "--", ":", "-.")
    for ax, (name, members) in zip(axes, fam.items()):
        vals = np.array([v for v, _ in members])
        norm = colors.Normalize(vals.min(), vals.max() if vals.max() > vals.min()
                                else vals.min() + 1)
        cmap = plt.get_cmap("viridis")
        n = len(members)
        for kV, V in enumerate(Vs):
            for k, (v, i) in enumerate(members):
                g, pb = boundary(res, i, V)
                dg = _grid_step(g * DEG)
                # Through the tabulated boundary banks themselves (markers at
                # the values of the table), widest first, so that variants
                # with the same boundary stay visible under each other.
                xs, ys = _staircase(pb * DEG, g * DEG, dg)
                lw = 1.2 + 3.0 * (n - 1 - k) / max(1, n - 1)
                ax.plot(xs, ys, color=cmap(norm(v)), lw=lw, ls=styles[kV % 4],
                        solid_capstyle="butt", zorder=2 + k)
                ax.plot(pb * DEG, g * DEG, ls="none", marker=_MARKERS[k % len(_MARKERS)],
                        ms=5, mfc="none", mec=cmap(norm(v)), mew=1.2, zorder=20 + k,
                        label=f"{name} = {v:.4g}" if kV == 0 else None)
        if Vs.size > 1:
            for kV, V in enumerate(Vs):
                ax.plot([], [], color="k", ls=styles[kV % 4], label=f"V = {V:g} m/s")
        ax.legend(loc="lower right", ncol=2 if n > 6 else 1,
                  title="markers: the tabulated boundary")
        fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax,
                     label=f"{name} [1/rad] (constant term)")
        _condition_plane(ax)
        ax.set_title(f"{len(members)} values of {name}; the domain lies to the right")
    if title is None:
        crit = res.definition.get("criterion", {})
        T = float(crit.get("T", "20.0"))
        title = (f"Sensitivity of the non-recovery boundary, Eq. (21) (style of paper Fig. 7)"
                 f"\nV = {', '.join(f'{v:g}' for v in Vs)} m/s, T = {T:g} s; smallest bank "
                 f"not recovered at each gamma0")
    fig.suptitle(title)
    return fig


@_styled
def sweep_spread_figure(res, title=None, percentiles=(10, 50, 90)):
    """Fraction of the variants recovered over (phi0, gamma0), with boundary percentiles.

    Parameters
    ----------
    res : spiralctl.sweep.store.SweepResult
        E.g. a Monte Carlo sweep (:func:`spiralctl.sweep.variants.variants_monte_carlo`).
    title : str, optional
    percentiles : tuple of float
        Percentiles over the variants of the boundary bank drawn at each gamma0 [%].

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..sweep.store import boundary, fraction_recovered

    Vs = np.unique(res.V)
    fig, axes = _panels(Vs.size, 8, 6)
    nv = len(res.labels)
    for ax, V in zip(axes, Vs):
        phi, gam, frac, _n = fraction_recovered(res, V)
        pd, gd = phi * DEG, gam * DEG
        dp = np.diff(pd).min() if pd.size > 1 else 1.0
        dg = np.diff(gd).min() if gd.size > 1 else 1.0
        m = ax.pcolormesh(np.append(pd - dp / 2, pd[-1] + dp / 2),
                          np.append(gd - dg / 2, gd[-1] + dg / 2), frac.T, cmap="RdYlGn",
                          vmin=0, vmax=1, shading="flat")
        ax.set_facecolor("0.8")  # NaN: no variant has a verdict there
        fig.colorbar(m, ax=ax, label="fraction of the variants recovered [-]")
        bs = np.array([boundary(res, i, V)[1] for i in range(nv)]) * DEG
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns
            for q, ls in zip(percentiles, (":", "-", "--", "-.")):
                # On the shaded cells, as the maps: the left edge of the cell
                # of the percentile's boundary bank, stepping at gamma0 cell edges.
                xs, ys = _staircase(np.nanpercentile(bs, q, axis=0) - dp / 2, gd, dg)
                ax.plot(xs, ys, color="k", lw=1.6, ls=ls, label=f"{q:g}th percentile")
        _condition_plane(ax)
        ax.set_title(f"V = {V:g} m/s")
    if title is None:
        crit = res.definition.get("criterion", {})
        T = float(crit.get("T", "20.0"))
        title = (f"Recovery by elevator only, Eq. (21), over {nv} variants: fraction "
                 f"recovered\n(of the variants with a trim and a verdict), T = {T:g} s; "
                 "grey: no variant trims")
    # below the maps, not over the boundary
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center",
               ncol=len(percentiles), title="boundary bank over the variants (the left edge "
               "of its cell)")
    fig.suptitle(title)
    return fig


def plot_sweep(res, path, kind="spread", **kw):
    """Write :func:`sweep_family_figure` (``kind="family"``) or
    :func:`sweep_spread_figure` (``kind="spread"``) of `res` to `path`."""
    fig = sweep_family_figure(res, **kw) if kind == "family" else sweep_spread_figure(res, **kw)
    return save(fig, path)


#: (label, unit, getter) of the time-history panels of :func:`recovery_figure`.
_RECOVERY_PANELS = (
    (r"$\phi$", "deg", lambda r: r.phi * DEG),
    (r"$\gamma$", "deg", lambda r: r.gamma * DEG),
    (r"$\alpha$", "deg", lambda r: r.alpha * DEG),
    (r"$\beta$", "deg", lambda r: r.beta * DEG),
    ("$p$", "deg/s", lambda r: r.p * DEG),
    ("$r$", "deg/s", lambda r: r.r * DEG),
    ("load factor $n$", "-", lambda r: r.load_factor),
    (r"$\delta_e$", "deg", lambda r: r.delta_e * DEG),
    (r"$\delta_a$", "deg", lambda r: r.delta_a * DEG),
    (r"$\delta_r$", "deg", lambda r: r.delta_r * DEG),
)


@_styled
def recovery_figure(responses, labels, title=None, alpha_stall=None):
    """Elevator-only against the recovery law: time histories and 3-D flight paths.

    Parameters
    ----------
    responses : list of Response
        E.g. ``[elevator_only, law]``.
    labels : list of str
        Legend entries.
    title : str, optional
        Figure title.
    alpha_stall : float, optional
        Drawn as a dashed line on the alpha panel [rad].

    Returns
    -------
    matplotlib.figure.Figure
        Ten time-history panels (phi, gamma, alpha, beta, p, r, load factor,
        the three surfaces) and the 3-D flight paths (north, east, height),
        as paper Fig. 2.
    """
    # 12 in wide: at the width of a page the tick labels stay about 13 px high.
    fig = plt.figure(figsize=(12, 11), layout="constrained")
    gs = fig.add_gridspec(5, 4, width_ratios=(1, 1, 0.9, 0.9))
    axes = [fig.add_subplot(gs[i // 2, i % 2]) for i in range(len(_RECOVERY_PANELS))]
    for ax, (name, unit, get) in zip(axes, _RECOVERY_PANELS):
        for resp, lab in zip(responses, labels):
            ax.plot(resp.t, get(resp), label=lab)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
    if alpha_stall is not None:
        axes[2].axhline(alpha_stall * DEG, color="k", ls="--", lw=0.8)
        axes[2].annotate(rf"stall, $\alpha_{{stall}}$ = {alpha_stall * DEG:g} deg",
                         (1.0, alpha_stall * DEG), xycoords=("axes fraction", "data"),
                         xytext=(-4, -3), textcoords="offset points", ha="right", va="top",
                         fontsize=NOTE_SIZE)
    axes[1].axhline(0.0, color="k", lw=0.5)
    for ax in axes[-2:]:
        ax.set_xlabel("time t [s]")
    ax3 = fig.add_subplot(gs[:, 2:], projection="3d")
    for resp, lab in zip(responses, labels):
        n, e, h = resp.position
        ax3.plot(e, n, h, label=lab)
        ax3.scatter([e[0]], [n[0]], [h[0]], color="k", s=12)
    _equal_3d(ax3, responses)
    # The to-scale box is long and thin here: drawn larger in its column, its ticks sparse.
    ax3.set_box_aspect(ax3.get_box_aspect(), zoom=1.1)
    ax3.yaxis.labelpad = 16
    ax3.set_title("flight paths (cf. paper Fig. 2), axes to scale")
    # one legend for every panel, below them (not over a curve)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center",
               ncol=len(labels))
    if title:
        fig.suptitle(title)
    return fig


def plot_recovery(responses, labels, path, **kw):
    """Write :func:`recovery_figure` to `path`."""
    return save(recovery_figure(responses, labels, **kw), path)


__all__ += ["recovery_figure", "plot_recovery"]


# -- the law's map next to the elevator-only map -----------------------------

def _class_panel(ax, table, V):
    """Shade the classes of speed `V` of `table` on `ax`, with the non-recovery boundary."""
    from matplotlib.colors import ListedColormap

    from ..maps.recovery import CLASSES, NON_RECOVERY

    sel = table.V == V
    phi_deg = np.unique(np.round(table.phi[sel] * DEG, 9))
    gam_deg = np.unique(np.round(table.gamma[sel] * DEG, 9))
    codes = np.array([CLASSES.index(c) for c in table.classification[sel]])
    codes = codes.reshape(phi_deg.size, gam_deg.size)
    dp = np.diff(phi_deg).min() if phi_deg.size > 1 else 1.0
    dg = np.diff(gam_deg).min() if gam_deg.size > 1 else 1.0
    ax.pcolormesh(np.append(phi_deg - dp / 2, phi_deg[-1] + dp / 2),
                  np.append(gam_deg - dg / 2, gam_deg[-1] + dg / 2), codes.T,
                  cmap=ListedColormap([_MAP_COLOURS[c] for c in CLASSES]),
                  vmin=-0.5, vmax=len(CLASSES) - 0.5, shading="flat")
    nonrec = np.isin(codes, [CLASSES.index(c) for c in NON_RECOVERY])
    b = _boundary_line(phi_deg, gam_deg, nonrec)
    if np.any(np.isfinite(b)):
        xs, ys = _staircase(b - dp / 2, gam_deg, dg)
        ax.plot(xs, ys, color="k", lw=2, label=BOUNDARY_LABEL + " (left edge of the first "
                "not-recovered or stall-limited cell)")
    _condition_plane(ax)
    return set(table.classification[sel])


@_styled
def law_map_figure(table, law_table, title=None, model=None):
    """The elevator-only map (paper Figs. 6-7) and the map with the recovery law, side by side.

    Parameters
    ----------
    table : spiralctl.maps.recovery.CellTable
        Elevator-only map (:func:`spiralctl.maps.recovery.recovery_map`).
    law_table : spiralctl.law.law.LawMap or spiralctl.maps.recovery.CellTable
        The law's map on the same grid (:func:`spiralctl.law.law.law_map`).
    title : str, optional
    model : str, optional
        The flight model, named in the titles (e.g. ``"speed free"``).

    Returns
    -------
    matplotlib.figure.Figure
        One row per speed: left elevator only (Eq. (21) with the stall-limited
        step search), right the recovery law flying; classes shaded, the
        non-recovery boundary drawn where there is one.
    """
    from matplotlib.patches import Patch

    from ..maps.recovery import CLASSES

    lt = getattr(law_table, "cells", law_table)
    V_all = np.unique(table.V)
    fig, axes = plt.subplots(V_all.size, 2, figsize=(13, 5.2 * V_all.size),
                             layout="constrained", squeeze=False)
    fig_no = "Fig. 6" if V_all.size == 1 else "Fig. 7"
    seen = set()
    for k, V in enumerate(V_all):
        seen |= _class_panel(axes[k, 0], table, V)
        seen |= _class_panel(axes[k, 1], lt, V)
        on = f", {model}" if model else ""
        axes[k, 0].set_title(f"elevator only, Eq. (21) (cf. paper {fig_no}), V = {V:g} m/s{on}")
        axes[k, 1].set_title(f"with the recovery law, V = {V:g} m/s{on}")
    handles = [Patch(facecolor=_MAP_COLOURS[c], edgecolor="0.5", label=c.replace("_", " "))
               for c in CLASSES if c in seen]
    line_h, _ = axes[0, 0].get_legend_handles_labels()
    # Outside the axes, below: a legend inside a panel hides its cells.
    fig.legend(handles=line_h[:1] + handles, loc="outside lower center",
               ncol=min(4, 1 + len(handles)), frameon=False)
    if title is None:
        title = (f"Non-recovery domain by elevator only (cf. paper {fig_no}) and with the "
                 f"recovery law; T = {table.T:g} s, alpha_stall = {table.alpha_stall * DEG:g} deg"
                 + (f"; {model} model" if model else ""))
    fig.suptitle(title)
    return fig


def plot_law_map(table, law_table, path, **kw):
    """Write :func:`law_map_figure` to `path`."""
    return save(law_map_figure(table, law_table, **kw), path)


__all__ += ["law_map_figure", "plot_law_map"]


# -- JSBSim cross-check ------------------------------------------------------------

@_styled
def crosscheck_figure(cc, title=None):
    """The three histories of a :class:`spiralctl.jsbsim.crosscheck.CrossCheck`, overlaid.

    JSBSim with the speed held (solid), JSBSim with the speed free (dotted)
    and spiralctl on its constant-speed model (dashed), in the eight panels
    of paper Figs. 4-5.
    """
    hs = [cc.held, cc.free, cc.spiralctl]
    styles = [{"color": "C0", "lw": 2.0}, {"color": "C2", "ls": ":", "lw": 1.8},
              {"color": "C3", "ls": "--", "lw": 1.5}]
    jt = cc.jsbsim_trim
    if title is None:
        title = (f"Cross-check of {cc.turn.aircraft.name}: {cc.d_delta_e * DEG:+.1f} deg "
                 f"elevator step in JSBSim and in spiralctl\nV = {jt.V:g} m/s, phi0 = "
                 f"{jt.phi * DEG:g} deg, gamma0 = {jt.gamma * DEG:.2f} deg")
    return response_figure(hs, labels=[h.label for h in hs], title=title, styles=styles)


def plot_crosscheck(cc, path, **kw):
    """Write :func:`crosscheck_figure` of `cc` to `path`."""
    save(crosscheck_figure(cc, **kw), path)


# -- the two recovery criteria side by side ---------------------------------------

#: Shades of :func:`criteria_figure`: (label, colour).
_CRIT_SHADES = (
    ("recovered by both criteria", "#4daf4a"),
    ("Eq. (21) only: meets it, then the dive resumes", "#ff7f00"),
    ("recovered by neither", "#e41a1c"),
    ("no gliding turn (trim infeasible)", "#d9d9d9"),
)


@_styled
def criteria_figure(table, title=None):
    """Where Eq. (21) and the sustained criterion disagree, one panel per speed.

    Parameters
    ----------
    table : spiralctl.maps.recovery.CellTable
        A map with both classes (``class_eq21``, ``class_sustained``).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    speeds = np.unique(table.V)
    fig, axes = _panels(speeds.size, 6.5, 5.2)
    cmap = ListedColormap([c for _l, c in _CRIT_SHADES])
    for ax, V in zip(axes, speeds):
        sel = table.V == V
        ph, gm = np.unique(table.phi[sel]), np.unique(table.gamma[sel])
        e, su = table.class_eq21[sel], table.class_sustained[sel]
        code = np.where(e == "trim_infeasible", 3, np.where(
            (e == "recovered") & (su == "recovered"), 0, np.where(e == "recovered", 1, 2)))
        Z = np.full((gm.size, ph.size), np.nan)
        ip = np.searchsorted(ph, table.phi[sel])
        ig = np.searchsorted(gm, table.gamma[sel])
        Z[ig, ip] = code
        dp = (ph[1] - ph[0]) if ph.size > 1 else 1.0
        dg = (gm[1] - gm[0]) if gm.size > 1 else 1.0
        ax.imshow(Z, origin="lower", aspect="auto", cmap=cmap, vmin=-0.5, vmax=3.5,
                  interpolation="nearest",
                  extent=[(ph[0] - dp / 2) * DEG, (ph[-1] + dp / 2) * DEG,
                          (gm[0] - dg / 2) * DEG, (gm[-1] + dg / 2) * DEG])
        n_diff = int(np.sum(code == 1))
        ax.set_title(f"V = {V:g} m/s: the criteria differ at {n_diff} cells")
        ax.set_xlabel(r"initial bank $\phi_0$ [deg]")
        ax.set_ylabel(r"initial flight-path angle $\gamma_0$ [deg]")
    fig.legend(handles=[Patch(color=c, label=lab) for lab, c in _CRIT_SHADES],
               loc="outside lower center", ncol=2)
    fig.suptitle(title or f"Elevator-only recovery by Eq. (21) and by the sustained criterion "
                          f"(T = {table.T:g} s)")
    return fig


@_styled
def horizon_figure(boundaries, V, title=None):
    """The non-recovery boundary (Eq. 21) for several horizons T.

    Parameters
    ----------
    boundaries : dict
        T [s] -> (gamma0 [rad] array, boundary bank [rad] array, NaN where
        every bank of the grid recovers).
    V : float
        Speed [m/s].

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
    styles = ("-o", "--s", "-.^", ":D")
    items = sorted(boundaries.items())
    for k, ((T, (g, pb)), st) in enumerate(zip(items, styles * 3)):
        # widest first, so that coinciding boundaries all show
        none = np.asarray(g)[~np.isfinite(pb)] * DEG
        where = (f" (no boundary at gamma0 = {', '.join(f'{v:g}' for v in none)} deg)"
                 if 0 < none.size <= 4 else
                 f" (no boundary at {none.size} gamma0)" if none.size else "")
        ax.plot(pb * DEG, g * DEG, st, ms=9 - 1.5 * k, lw=3.2 - 0.7 * k, mfc="none",
                label=f"T = {T:g} s{where}")
    ax.set_xlabel(r"boundary bank $\phi_b$ [deg] (smallest not recovered)")
    ax.set_ylabel(r"initial flight-path angle $\gamma_0$ [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", title="horizon of Eq. (21)")
    ax.set_title(title or f"The boundary of non-recovery moves with the horizon T "
                          f"(V = {V:g} m/s)")
    return fig


__all__ += ["criteria_figure", "horizon_figure"]


# -- eigenvalues of linear models ---------------------------------------------------

@_styled
def eigenvalue_figure(sets, title=None):
    """Eigenvalues of one or more linear models on the complex plane.

    Parameters
    ----------
    sets : dict
        Legend label -> array of complex eigenvalues [1/s]. Each set gets its
        own marker, so that coinciding sets stay visible.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax, axz) = plt.subplots(1, 2, figsize=(10, 4.2), layout="constrained")
    markers = ("o", "x", "+", "s", "^")
    for k, (label, lam) in enumerate(sets.items()):
        lam = np.asarray(lam, complex)
        sty = dict(marker=markers[k % len(markers)], linestyle="none", label=label,
                   markersize=9 if k else 7, markerfacecolor="none" if k == 0 else None)
        ax.plot(lam.real, lam.imag, **sty)
        slow = np.abs(lam) < 1.0
        axz.plot(lam.real[slow], lam.imag[slow], **sty)
    for a in (ax, axz):
        a.axvline(0, color="k", lw=0.8)
        a.axhline(0, color="k", lw=0.8)
        a.set_xlabel(r"Re $\lambda$ [1/s]")
        a.set_ylabel(r"Im $\lambda$ [rad/s]")
        a.grid(True, alpha=0.3)
    ax.set_title("all modes")
    axz.set_title(r"slow modes ($|\lambda| < 1$ 1/s)")
    # below the panels, not over a root
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center",
               ncol=min(len(sets), 3))
    if title:
        fig.suptitle(title)
    return fig


# -- a continuous metric of the map's cells ------------------------------------------

#: Map metrics: CellTable attribute -> (label, unit, scale from SI).
MAP_METRICS = {
    "height_lost": ("height lost to t*", "m", 1.0),
    "height_lost_total": ("height lost over the run", "m", 1.0),
    "t_recovery": ("time to recover t* (Eq. 21)", "s", 1.0),
    "load_factor_max": ("peak load factor", "-", 1.0),
    "alpha_max": ("peak angle of attack", "deg", DEG),
    "V_max": ("peak speed (speed free)", "m/s", 1.0),
}


@_styled
def metric_map_figure(table, metric, title=None):
    """One continuous metric of the recovering step of each cell, over (phi0, gamma0).

    Cells that do not recover (by the table's criterion) or have no trim are
    left blank (white), with the class boundary kept readable by a hatched
    grey for ``trim_infeasible``. One panel per speed.

    Parameters
    ----------
    table : spiralctl.maps.recovery.CellTable
    metric : str
        A key of :data:`MAP_METRICS`.
    """
    if metric not in MAP_METRICS:
        raise ValueError(f"metric must be one of {', '.join(MAP_METRICS)}, got {metric!r}")
    label, unit, k = MAP_METRICS[metric]
    speeds = np.unique(table.V)
    fig, axes = _panels(speeds.size, 6.8, 5.6)
    vals_all = np.asarray(getattr(table, metric), float) * k
    vmax = np.nanmax(vals_all) if np.any(np.isfinite(vals_all)) else 1.0
    vmin = np.nanmin(vals_all) if np.any(np.isfinite(vals_all)) else 0.0
    for ax, V in zip(axes, speeds):
        sel = table.V == V
        ph, gm = np.unique(table.phi[sel]), np.unique(table.gamma[sel])
        Z = np.full((gm.size, ph.size), np.nan)
        I = np.full((gm.size, ph.size), np.nan)
        ip, ig = np.searchsorted(ph, table.phi[sel]), np.searchsorted(gm, table.gamma[sel])
        Z[ig, ip] = vals_all[sel]
        I[ig, ip] = np.where(table.classification[sel] == "trim_infeasible", 1.0, np.nan)
        dp = _grid_step(ph * DEG)
        dg = _grid_step(gm * DEG)
        xe = np.append(ph * DEG - dp / 2, ph[-1] * DEG + dp / 2)
        ye = np.append(gm * DEG - dg / 2, gm[-1] * DEG + dg / 2)
        m = ax.pcolormesh(xe, ye, Z, cmap="viridis", vmin=vmin, vmax=vmax, shading="flat")
        ax.pcolormesh(xe, ye, I, cmap="Greys", vmin=0, vmax=3, shading="flat")
        n_rec = int(np.sum(np.isfinite(Z)))
        ax.set_title(f"V = {V:g} m/s ({n_rec} cells recover; white: no recovery, grey: no "
                     "trim)")
        _condition_plane(ax)
    fig.colorbar(m, ax=axes, label=f"{label} [{unit}]", shrink=0.9)
    fig.suptitle(textwrap.fill(title or f"{label[0].upper() + label[1:]} of the largest "
                               f"recovering elevator step (criterion {table.criterion}, "
                               f"T = {table.T:g} s)", int(fig.get_figwidth() * 10)))
    return fig


__all__ += ["metric_map_figure", "MAP_METRICS"]


# -- the missing data bounded ---------------------------------------------------------

@_styled
def study_figure(res, default_boundary=None, title=None):
    """The readings of the unknowns, consistent or not, and the boundary bands over the
    consistent set (:mod:`spiralctl.analysis.study`).

    Parameters
    ----------
    res : spiralctl.analysis.study.StudyResult
    default_boundary : ndarray, optional
        The shipped aircraft's boundary at 35 m/s [rad], drawn for comparison.
    """
    ok = res.consistent
    Cnb = np.array([r.Cnb for r in res.readings])
    Cnr1 = np.array([r.Cnr_1 for r in res.readings])
    a_s = np.degrees([r.alpha_stall for r in res.readings])
    T = np.array([r.T for r in res.readings])
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.8), layout="constrained")
    for ax, (x, y, xl, yl) in zip(axes[:2], ((Cnb, Cnr1, r"$C_{n_\beta}$ [1/rad]",
                                              r"alpha term of $C_{n_r}$ [1/rad$^2$]"),
                                             (a_s, T, r"$\alpha_{stall}$ [deg]",
                                              "horizon T of Eq. (21) [s]"))):
        ax.scatter(x[~ok], y[~ok], marker="x", color="tab:red", label="inconsistent")
        ax.scatter(x[ok], y[ok], marker="o", facecolors="none", edgecolors="tab:green",
                   label="consistent with S1-S6")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(True, alpha=0.3)
    axes[0].scatter([0.065], [0.0], marker="*", s=160, color="k", label="shipped reading")
    axes[1].scatter([15.0], [20.0], marker="*", s=160, color="k")
    # Outside the axes, below: inside, the legend hid some of the readings.
    fig.legend(*axes[0].get_legend_handles_labels(),
               loc="outside lower left", ncol=3, frameon=False)
    ax = axes[2]
    g = res.gamma_grid * DEG
    b = res.boundary[ok, 1] * DEG
    if b.shape[0]:
        import warnings

        with warnings.catch_warnings():  # gamma0 where no reading has a boundary: NaN
            warnings.simplefilter("ignore", RuntimeWarning)
            p10, p50, p90 = (np.nanpercentile(b, q, axis=0) for q in (10, 50, 90))
        ax.fill_betweenx(g, p10, p90, color="tab:blue", alpha=0.25,
                         label="10-90 % of the consistent readings")
        ax.plot(p50, g, color="tab:blue", lw=2, label="median")
    if default_boundary is not None:
        ax.plot(np.asarray(default_boundary) * DEG, g, "k--", lw=1.5, label="shipped reading")
    ax.set_xlabel(r"boundary bank $\phi_b$ [deg] (smallest not recovered)")
    ax.set_ylabel(r"initial flight-path angle $\gamma_0$ [deg]")
    ax.set_title("boundary of non-recovery at V = 35 m/s")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)  # below the axes
    fig.suptitle(title or f"The paper's missing data bounded: {int(ok.sum())} of "
                          f"{ok.size} readings (the shipped one included) are consistent "
                          f"with every statement of the paper")
    return fig


__all__ += ["study_figure"]


#: Colours of the handling-qualities levels (0: the turn does not trim).
_HQ_COLOURS = {0: "0.85", 1: "#4daf4a", 2: "#ffd92f", 3: "#ff7f00", 4: "#e41a1c"}


@_styled
def hq_figure(grid, title=None):
    """Handling-qualities levels over the envelope (V x phi), one panel per requirement.

    Parameters
    ----------
    grid : spiralctl.analysis.hq.HQGrid
        From :func:`spiralctl.analysis.hq.assess_grid`.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        Panels: roll-mode time constant (MIL-F-8785C 3.3.1.2, Table VII),
        spiral time to double (3.3.1.3, Table VIII; off wings level an
        extension of the requirement, hatched), Dutch-roll zeta_d, wn_d and
        zeta_d*wn_d (3.3.1.1, Table VI) and the worst level of all; each
        cell coloured by its level, the limits of each level in the panel
        title, a caption under the figure.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from ..analysis.hq import LEVEL_NAMES, QUANTITIES

    V, ph = grid.V, grid.phi * DEG
    dV = np.diff(V).min() if V.size > 1 else 1.0
    dp = np.diff(ph).min() if ph.size > 1 else 1.0
    xe = np.append(V - dV / 2, V[-1] + dV / 2)
    ye = np.append(ph - dp / 2, ph[-1] + dp / 2)
    cmap = ListedColormap([_HQ_COLOURS[k] for k in range(5)])
    worst = np.max(np.stack([grid.levels[q] for q in QUANTITIES]), axis=0)
    worst = np.where(np.min(np.stack([grid.levels[q] for q in QUANTITIES]), axis=0) == 0, 0, worst)
    panels = [(q, grid.levels[q]) for q in QUANTITIES] + [("worst", worst)]
    fig, axes = plt.subplots(2, 3, figsize=(12.5, 10), layout="constrained", sharex=True,
                             sharey=True)
    symbols = {"roll_tau": r"$\tau_R$", "spiral_t2": "$T_2$", "dr_zeta": r"$\zeta_d$",
               "dr_wn": r"$\omega_{n,d}$", "dr_zeta_wn": r"$\zeta_d\omega_{n,d}$"}
    for ax, (q, lev) in zip(axes.flat, panels):
        ax.pcolormesh(xe, ye, lev.T, cmap=cmap, vmin=-0.5, vmax=4.5, shading="flat",
                      edgecolors="w", linewidth=0.3)
        if q == "worst":
            ax.set_title("worst level of the five\n(spiral in a bank included)")
        else:
            lim = grid.limits[q]
            op = "\u2265" if lim.bound == "min" else "\u2264"
            lims = ", ".join(f"L{k} {op} {v:g}" for k, v in enumerate(lim.values, 1)
                             if v is not None)
            u = "" if lim.unit == "-" else f" {lim.unit}"
            ax.set_title(f"{QUANTITIES[q][1].split(' ', 1)[0]} {symbols[q]} "
                         f"({lim.source.replace('MIL-F-8785C ', '')})\n{lims}{u}")
            val = grid.values[q]
            for i in range(V.size):
                for j in range(ph.size):
                    v = val[i, j]
                    if np.isfinite(v) and V.size * ph.size <= 120:
                        # short labels (the CSV has every digit), large enough to read
                        txt = f"{v:.0f}" if abs(v) >= 9.5 else f"{v:.2g}"
                        ax.text(V[i], ph[j], txt, ha="center", va="center", fontsize=CELL_SIZE)
                    elif np.isinf(v) and V.size * ph.size <= 120:
                        ax.text(V[i], ph[j], "stable", ha="center", va="center", fontsize=CELL_SIZE - 1.5)
        if q in ("spiral_t2", "worst"):
            # The spiral requirement applied as an extension, in a bank: each banked
            # cell that trims is hatched (wings level, the requirement itself, is not).
            _hatch_cells(ax, xe, ye, (lev != 0) & (np.abs(ph) > 1e-9)[None, :], "//", "0.35")
        ax.set_xlim(xe[0], xe[-1])
        ax.set_ylim(ye[0], ye[-1])
    for ax in axes[-1]:
        ax.set_xlabel("speed V [m/s]")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"bank angle $\phi$ [deg]")
    present = set(np.unique(worst).tolist())
    for q in QUANTITIES:
        present |= set(np.unique(grid.levels[q]).tolist())
    handles = [Patch(facecolor=_HQ_COLOURS[k], edgecolor="0.5",
                     label=LEVEL_NAMES.get(k, "no trim") if k else "turn does not trim")
               for k in range(5) if k in present]
    handles.append(Patch(facecolor="none", hatch="//", edgecolor="0.35",
                         label="spiral requirement applied in a bank (extension)"))
    if title is None:
        title = (f"Handling-qualities levels (MIL-F-8785C), Class {grid.cls}, category "
                 f"{grid.category}, gamma = {grid.gamma * DEG:g} deg")
    fig.suptitle(title)
    _legend_and_caption(
        fig, handles,
        "Each cell: the level of the mode of the linear model about the gliding turn (exact "
        "Jacobians of Eqs. (1)-(7), constant speed), numbers = the value judged (tau_R, T2 "
        "in s; wn, zeta*wn in rad/s). MIL-F-8785C 3.3.1.3 is stated wings level; in a bank "
        "the time to double of the slow lateral mode (the spiral-path pair's envelope) is "
        "compared with Table VIII as an extension (hatched). A value at a limit meets it; "
        "worse than Level 3 = fails the Level 3 limit.", ncol=3)
    return fig


def plot_hq(grid, path, **kw):
    """Write :func:`hq_figure` to `path`."""
    save(hq_figure(grid, **kw), path)


__all__ += ["hq_figure", "plot_hq"]


#: Names of the recoverers of the reaction-time figures.
_RECOVERER_LABELS = {"law": "recovery law", "elevator": "alpha-command pull",
                     "pilot": "sequenced pilot (level, then pull)"}


@_styled
def delay_map_figure(maps, d_delta_e, title=None):
    """Height needed to recover over (phi0, gamma0), one panel per recoverer and delay.

    Parameters
    ----------
    maps : dict
        Recoverer (``"law"``, ``"pilot"``, ``"elevator"``) -> {tau [s]:
        :class:`spiralctl.law.law.LawMap`} (:func:`spiralctl.law.law.delay_map`, one
        speed, one grid).
    d_delta_e : float
        Elevator step flown before the recovery [rad] (for the caption).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        Rows: recoverers; columns: delays. Recovered cells coloured by the
        height lost from t = 0 to t* (Eq. 21) on one shared scale; cells not
        recovered in red (hatched: stalled before the recovery engaged),
        cells that do not trim in grey.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from ..law.law import stalled_before_recovery

    recs = list(maps)
    taus = sorted(next(iter(maps.values())))
    hmax = max(float(np.nanmax(np.where(m.cells.classification == "recovered",
                                        m.cells.height_lost, np.nan)))
               for r in recs for m in maps[r].values()
               if np.any(m.cells.classification == "recovered"))
    # Narrow panels (the delay over the columns, the recoverer at each row's left), at
    # least 9 in wide in all, so that the page shows their text large enough to read.
    fig, axes = plt.subplots(len(recs), len(taus), figsize=(max(3.0 * len(taus) + 1.6, 9.0),
                                                            3.0 * len(recs) + 1.2),
                             layout="constrained", squeeze=False, sharex=True, sharey=True)
    mesh = None
    for i, r in enumerate(recs):
        for k, tau in enumerate(taus):
            ax, c = axes[i, k], maps[r][tau].cells
            phd = np.unique(np.round(c.phi * DEG, 9))
            gmd = np.unique(np.round(c.gamma * DEG, 9))
            shape = (phd.size, gmd.size)
            dp = np.diff(phd).min() if phd.size > 1 else 1.0
            dg = np.diff(gmd).min() if gmd.size > 1 else 1.0
            xe = np.append(phd - dp / 2, phd[-1] + dp / 2)
            ye = np.append(gmd - dg / 2, gmd[-1] + dg / 2)
            cls = c.classification.reshape(shape)
            stall = stalled_before_recovery(maps[r][tau]).reshape(shape)
            code = np.full(shape, np.nan)
            code[cls == "trim_infeasible"] = 0
            code[(cls != "trim_infeasible") & (cls != "recovered")] = 1
            ax.pcolormesh(xe, ye, code.T, cmap=ListedColormap(["#bababa", "#d6604d"]),
                          vmin=-0.5, vmax=1.5, shading="flat")
            _hatch_cells(ax, xe, ye, stall, "xxx", "k")  # stalled first: over the red
            h = np.where(cls == "recovered", c.height_lost.reshape(shape), np.nan)
            mesh = ax.pcolormesh(xe, ye, h.T, cmap="viridis", vmin=0.0, vmax=hmax,
                                 shading="flat")
            if i == 0:
                ax.set_title(f"reaction time tau = {tau:g} s")
            _condition_plane(ax)
            if i < len(recs) - 1:
                ax.set_xlabel("")
            if k > 0:
                ax.set_ylabel("")
            else:
                ax.set_ylabel(f"{_RECOVERER_LABELS.get(r, r)}\n" + ax.get_ylabel())
    fig.colorbar(mesh, ax=axes, label="height needed to recover [m]",
                 shrink=0.8 if len(recs) > 1 else 1.0)
    handles = [Patch(facecolor="#d6604d", label="not recovered within T"),
               Patch(facecolor="#d6604d", hatch="xxx", edgecolor="k",
                     label="not recovered: stalled before the recovery started"),
               Patch(facecolor="#bababa", label="turn does not trim")]
    _legend_and_caption(
        fig, handles, "Each cell: a gliding turn (phi0, gamma0) trimmed, the elevator stepped "
        "at t = 0, the recovery engaged at t = tau; colour = height lost from t = 0 to t* "
        "(Eq. 21). Constant-speed model.", ncol=3)
    width = fig.get_figwidth()
    V = float(np.unique(next(iter(maps[recs[0]].values())).cells.V)[0])
    if title is None:
        title = (f"Reaction time: height needed to recover, V = {V:g} m/s; the elevator "
                 f"{d_delta_e * DEG:+g} deg step (as in paper Fig. 4) is flown until t = tau, "
                 "then the recovery starts")
    fig.suptitle(textwrap.fill(title, int(width * 10)))
    return fig


@_styled
def minimum_altitude_figure(tables, title=None):
    """The "minimum altitude for recovery" curves: height needed against the bank limit.

    Parameters
    ----------
    tables : dict
        Recoverer -> rows of :func:`spiralctl.law.law.minimum_altitude`.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        Left: for each recoverer (line style) and delay (colour), the largest
        height lost over every recovered spiral dive with |phi0| up to the bank
        limit (all glide angles of the map). Right: the number of those dives
        the recovery does not save.
    """
    styles = {"law": "-", "pilot": "--", "elevator": ":"}
    # distinct markers (hollow and large, filled and small): curves that coincide show both
    marks = {"law": dict(marker="o", ms=7, mfc="none"), "pilot": dict(marker="s", ms=3),
             "elevator": dict(marker="^", ms=5, mfc="none")}
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(15.5, 5.2), layout="constrained")
    taus = sorted(next(iter(tables.values()))[0]["height_m"])
    colours = plt.cm.plasma(np.linspace(0.0, 0.8, len(taus)))
    for r, rows in tables.items():
        b = [row["bank_max_deg"] for row in rows]
        for tau, col in zip(taus, colours):
            lab = f"{_RECOVERER_LABELS.get(r, r)}, tau = {tau:g} s"
            mk = marks.get(r, dict(marker="o", ms=3))
            ax.plot(b, [row["height_m"][tau] for row in rows], styles.get(r, "-"), color=col,
                    label=lab, **mk)
            ax2.plot(b, [row["lost"][tau] for row in rows], styles.get(r, "-"), color=col,
                     label=lab, **mk)
    ax.set_xlabel(r"bank limit: every spiral dive with $|\phi_0|$ up to [deg]")
    ax.set_ylabel("height needed to recover [m]")
    ax.set_title("minimum altitude for recovery (worst recovered case;\n"
                 "the dives not recovered are counted on the right only)")
    ax2.set_xlabel(r"bank limit [deg]")
    ax2.set_ylabel("spiral dives not recovered [cells]")
    ax2.set_title("dives the recovery does not save (not counted on the left)")
    for a in (ax, ax2):
        a.grid(True, alpha=0.3)
    ax2.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0))  # beside the data
    if title is not None:
        fig.suptitle(title)
    fig.get_layout_engine().set(rect=(0, 0.10, 1, 0.90))
    fig.text(0.01, 0.005,
             "Height needed = the largest height lost from t = 0 to t* (Eq. 21: gamma > 0 and "
             "rising) over every recovered dive with |phi0| up to the bank limit and any glide "
             "angle of the map.\nCurves that coincide are drawn over one another (the "
             "markers tell them apart). The model flies at constant speed (no speed build-up "
             "in the dive),\nso the heights are those of the paper's model, not of a real "
             "aircraft gaining speed.", fontsize=NOTE_SIZE, va="bottom", ha="left")
    return fig


__all__ += ["delay_map_figure", "minimum_altitude_figure"]


@_styled
def model_comparison_figure(comparisons, titles, title=None):
    """The same elevator steps on the constant-speed and the speed-free models.

    One column per case (e.g. paper Figs. 4 and 5), rows gamma, phi, V, load
    factor and alpha; the constant-speed response dashed, the speed-free one
    solid, the time at which their gamma differ by more than the tolerance
    dotted, V_NE and the limit load factor drawn where the axes reach them.

    Parameters
    ----------
    comparisons : list of spiralctl.analysis.compare_models.ModelComparison
    titles : list of str
        Column headings.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    rows = (("gamma", r"$\gamma$ [deg]", lambda r: r.gamma * DEG),
            ("phi", r"$\phi$ [deg]", lambda r: r.phi * DEG),
            ("V", "$V$ [m/s]", lambda r: r.V),
            ("n", "load factor $n$ [-]", lambda r: r.load_factor),
            ("alpha", r"$\alpha$ [deg]", lambda r: r.alpha * DEG))
    n = len(comparisons)
    fig, axes = plt.subplots(len(rows), n, figsize=(5.8 * n, 12), sharex=True,
                             layout="constrained", squeeze=False)
    for j, (c, head) in enumerate(zip(comparisons, titles)):
        ac = c.turn.aircraft
        for i, (name, ylab, get) in enumerate(rows):
            ax = axes[i, j]
            ax.plot(c.constant.t, get(c.constant), "--", color="tab:blue",
                    label="constant speed (paper)")
            ax.plot(c.free.t, get(c.free), "-", color="tab:orange",
                    label=f"speed free (thrust {c.turn.thrust_law.kind})")
            for r, col in ((c.constant, "tab:blue"), (c.free, "tab:orange")):
                if r.t_recovery is not None:
                    ax.axvline(r.t_recovery, color=col, ls=":", lw=1.0)
            if c.t_depart is not None:
                ax.axvspan(0, c.t_depart, color="0.92", zorder=0,
                           label=(f"|d gamma| < {c.gamma_tol * DEG:g} deg" if i == 0 else None))
            lo, hi = ax.get_ylim()
            if name == "V" and math.isfinite(ac.V_NE) and ac.V_NE <= 1.1 * hi:
                ax.axhline(ac.V_NE, color="tab:red", lw=1.0, label="V_NE")
            if name == "n" and ac.n_limit <= 1.1 * hi:
                ax.axhline(ac.n_limit, color="tab:red", lw=1.0, label="limit load factor")
            if name == "alpha":
                ax.axhline(ac.alpha_stall * DEG, color="tab:red", lw=1.0, label="alpha_stall")
            if name == "gamma":
                ax.axhline(0.0, color="0.5", lw=0.6)
            ax.set_ylabel(ylab)
            ax.grid(True, alpha=0.3)
        axes[0, j].set_title(head)
        axes[-1, j].set_xlabel("time t [s]")
    # One legend per row, outside the axes at the right: inside, it hid the curves.
    for i in range(len(rows)):
        axes[i, -1].legend(loc="upper left", bbox_to_anchor=(1.02, 1.0),
                           borderaxespad=0.0)
    if title:
        fig.suptitle(title)
    return fig


@_styled
def model_maps_figure(cs_table, sf_table, title=None):
    """The elevator-only maps on the constant-speed and the speed-free model, side by side.

    One row per speed; each right panel's title counts the cells whose class
    changes with speed free.
    """
    from matplotlib.patches import Patch

    from ..maps.recovery import CLASSES

    V_all = np.unique(cs_table.V)
    fig, axes = plt.subplots(V_all.size, 2, figsize=(13, 5.2 * V_all.size),
                             layout="constrained", squeeze=False)
    seen = set()
    for k, V in enumerate(V_all):
        seen |= _class_panel(axes[k, 0], cs_table, V)
        seen |= _class_panel(axes[k, 1], sf_table, V)
        sel = cs_table.V == V
        changed = int(np.sum(cs_table.classification[sel] != sf_table.classification[sel]))
        axes[k, 0].set_title(f"constant speed (the paper's model), V = {V:g} m/s")
        axes[k, 1].set_title(f"speed free (thrust held at trim), V0 = {V:g} m/s: "
                             f"{changed} cells change class")
    handles = [Patch(facecolor=_MAP_COLOURS[c], edgecolor="0.5", label=c.replace("_", " "))
               for c in CLASSES if c in seen]
    line_h, _ = axes[0, 0].get_legend_handles_labels()
    # Outside the axes, below: a legend inside a panel hides its cells.
    fig.legend(handles=line_h[:1] + handles, loc="outside lower center",
               ncol=min(4, 1 + len(handles)), frameon=False)
    fig.suptitle(title or "What the constant-speed assumption costs: the elevator-only maps "
                          f"(Eq. 21, T = {cs_table.T:g} s) on both models")
    return fig


__all__ += ["model_maps_figure"]


# -- the JSBSim fleet ranked -----------------------------------------------------

@_styled
def fleet_figure(result, title=None):
    """Boundary bank of the elevator-only map per aircraft and speed (a dot chart).

    One line per aircraft and speed factor of a :class:`spiralctl.jsbsim.fleet.FleetResult`
    (in its ranking, most susceptible at the top), a marker per flight-path
    angle of the maps (constant-speed model); a row without a boundary on the
    map is drawn as an open marker at the largest bank it trims and flies
    (no non-recovery up to there).
    """
    from ..jsbsim.fleet import boundary_at, reach_at

    rows = [r for r in result.rows if r["refused"] is None]
    gammas = result.settings["gammas"]
    top = max(result.settings["phi_grid"]) * DEG
    fig, ax = plt.subplots(figsize=(9.5, 2.4 + 0.32 * max(len(rows), 1)))
    marks = ("o", "s", "^", "D", "v")
    for j, g in enumerate(gammas):
        xs, ys, xo, yo = [], [], [], []
        for i, r in enumerate(rows):
            b = boundary_at(r, g)
            if b is None:
                reach = reach_at(r, g)
                if reach is not None:
                    xo.append(reach * DEG)
                    yo.append(i)
            else:
                xs.append(b * DEG)
                ys.append(i)
        c = f"C{j}"
        ax.plot(xs, ys, marks[j % len(marks)], color=c, ms=7,
                label=f"gamma0 = {g * DEG:g} deg")
        if xo:
            ax.plot(xo, yo, marks[j % len(marks)], mfc="none", color=c, ms=7)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([f"{r['aircraft']}  {r['speed_factor']:g} V_s ({r['V']:.1f} m/s)"
                        for r in rows])
    ax.set_ylim(len(rows) - 0.5, -0.5)  # the first (most susceptible) at the top
    ax.set_xlim(-2, top + 4)
    ax.set_xlabel("bank of non-recovery by elevator only, phi0 [deg]")
    ax.set_ylabel("aircraft, speed [m/s]")
    ax.grid(True, axis="x", alpha=0.4)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    n_ref = sum(1 for r in result.rows if r["refused"] is not None)
    ax.set_title(title or ("JSBSim aircraft ranked by the spiral dive, most susceptible at "
                           "the top\nconstant-speed model; open marker: no non-recovery up "
                           "to the largest bank that trims\n"
                           + (f"({n_ref} refused rows not shown)" if n_ref else "")))
    fig.tight_layout()
    return fig


def plot_fleet(result, path, **kw):
    """Write :func:`fleet_figure` of `result` to `path`; the path written."""
    return save(fleet_figure(result, **kw), path)
