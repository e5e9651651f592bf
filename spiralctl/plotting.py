"""Figures. The only module of spiralctl that imports matplotlib.

Degrees on every axis (radians inside the package), each axis labelled with
its unit, each title naming the paper figure it reproduces.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["plot_response", "response_figure", "save", "linear_comparison_figure",
           "plot_linear_comparison", "map_figure", "plot_map"]

DEG = 180 / math.pi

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


def response_figure(responses, labels=None, title=None, styles=None):
    """Time histories like paper Figs. 4-5: alpha, q, beta, p, r, phi, theta, gamma.

    Parameters
    ----------
    responses : Response or list of Response
        Overlaid on the same axes (e.g. nonlinear and linear models).
    labels : list of str, optional
        Legend entries.
    title : str, optional
        Figure title; a default names the condition and paper Figs. 4-5.
    styles : list of dict, optional
        Keyword arguments for each response's lines.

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
        for resp, lab, sty in zip(responses, labels, styles):
            ax.plot(resp.t, get(resp), label=lab, **sty)
        ax.set_ylabel(f"{_GREEK[name]} [{unit}]")
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time t [s]")
    if any(labels):
        axes.flat[0].legend(fontsize="small")
    if title is None:
        r0 = responses[0]
        tr = r0.turn
        title = (f"Response to a {r0.d_delta_e * DEG:+.1f} deg elevator step (cf. paper Figs. 4-5)\n"
                 f"V = {tr.V:g} m/s, phi0 = {tr.phi * DEG:g} deg, gamma0 = {tr.gamma * DEG:g} deg")
    fig.suptitle(title)
    return fig


def save(fig, path):
    """Write `fig` to `path` and close it."""
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_response(resp, path, **kw):
    """Write :func:`response_figure` of `resp` to `path`."""
    save(response_figure(resp, **kw), path)


def linear_comparison_figure(cmp):
    """Paper Figs. 8-9 side by side: nonlinear vs each linear model.

    Left (Fig. 8): the linear model about the equilibrium gliding turn;
    right (Fig. 9): about the longitudinal quasi-equilibrium. Panels as in
    Figs. 4-5 (alpha, q, beta, p, r, phi, theta, gamma), degrees on the
    axes; linear with triangles, nonlinear with circles, as in the paper.

    Parameters
    ----------
    cmp : spiralctl.linear.LinearComparison

    Returns
    -------
    matplotlib.figure.Figure
    """
    nl = cmp.nonlinear
    tr = nl.turn
    fig = plt.figure(figsize=(18, 10), layout="constrained")
    subs = fig.subfigures(1, 2)
    every = max(1, len(cmp.t) // 25)
    for sf, lin, key, fig_no, what in (
            (subs[0], cmp.linear_turn, "turn", 8, "equilibrium gliding turn"),
            (subs[1], cmp.linear_qe, "qe", 9, "longitudinal quasi-equilibrium")):
        axes = sf.subplots(4, 2, sharex=True)
        for ax, (name, unit, get) in zip(axes.flat, _PANELS):
            ax.plot(nl.t, get(nl), "-o", ms=3, markevery=every, color="C0",
                    label="nonlinear equations")
            ax.plot(lin.t, get(lin), "-^", ms=3, markevery=every, color="C3",
                    label="linear equations")
            ax.set_ylabel(f"{_GREEK[name]} [{unit}]")
            ax.grid(True, alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("time t [s]")
        axes.flat[0].legend(fontsize="small")
        rms = cmp.rms[key]
        sf.suptitle(f"Fig. {fig_no} of the paper: linearization about the {what}\n"
                    f"RMS error 0-{cmp.rms_window:g} s: phi {rms['phi'] * DEG:.2f} deg, "
                    f"gamma {rms['gamma'] * DEG:.2f} deg, p {rms['p'] * DEG:.2f} deg/s")
    fig.suptitle(f"{nl.d_delta_e * DEG:+.1f} deg elevator step from V = {tr.V:g} m/s, "
                 f"phi0 = {tr.phi * DEG:g} deg, gamma0 = {tr.gamma * DEG:g} deg",
                 fontsize="large")
    return fig


def plot_linear_comparison(cmp, path):
    """Write :func:`linear_comparison_figure` of `cmp` to `path`."""
    save(linear_comparison_figure(cmp), path)


# -- non-recovery maps (paper Figs. 6-7) ---------------------------------------

#: Colour of each class of :data:`spiralctl.recovery.CLASSES` on the maps.
_MAP_COLOURS = {"recovered": "#d9f0d3", "not_recovered": "#d6604d", "stall_limited": "#f4a582",
                "trim_infeasible": "#bababa", "numerical_fault": "#2166ac"}


def _boundary_line(phi_deg, gam_deg, nonrec):
    """For each gamma0, the smallest bank phi0 of the non-recovery domain (NaN if none)."""
    out = np.full(gam_deg.size, np.nan)
    for j in range(gam_deg.size):
        hit = np.flatnonzero(nonrec[:, j])
        if hit.size:
            out[j] = phi_deg[hit[0]]
    return out


def map_figure(table, title=None):
    """Classified (phi0, gamma0) map with the non-recovery boundary, as paper Figs. 6-7.

    Parameters
    ----------
    table : spiralctl.recovery.CellTable
        Cells on a V x phi x gamma grid (as :func:`spiralctl.recovery.recovery_map`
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
    from matplotlib.patches import Patch

    from .recovery import CLASSES

    V_all = np.unique(table.V)
    fig, ax = plt.subplots(figsize=(8, 6), layout="constrained")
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
        nonrec = np.isin(codes, [CLASSES.index("not_recovered"), CLASSES.index("stall_limited")])
        b = _boundary_line(phi_deg, gam_deg, nonrec)
        dp = np.diff(phi_deg).min() if phi_deg.size > 1 else 1.0
        ax.step(b - dp / 2, gam_deg, where="mid", color="k", lw=2, ls=styles[k % 4],
                label=f"boundary of non-recovery, V = {V:g} m/s")
    handles = [Patch(facecolor=_MAP_COLOURS[c], edgecolor="0.5", label=c.replace("_", " "))
               for c in CLASSES if np.any(table.classification[table.V == V_all[0]] == c)]
    line_h, _ = ax.get_legend_handles_labels()
    ax.legend(handles=line_h + handles, fontsize="small", loc="upper right")
    ax.set_xlabel(r"initial bank angle $\phi_0$ [deg]")
    ax.set_ylabel(r"initial flight-path angle $\gamma_0$ [deg]")
    ax.grid(True, alpha=0.3)
    if title is None:
        vs = ", ".join(f"{v:g}" for v in V_all)
        fig_no = "Fig. 6" if V_all.size == 1 else "Fig. 7"
        title = (f"Non-recovery domain by elevator only, Eq. (21) (cf. paper {fig_no})\n"
                 f"V = {vs} m/s, T = {table.T:g} s, "
                 f"alpha_stall = {table.alpha_stall * DEG:g} deg")
    ax.set_title(title)
    return fig


def plot_map(table, path, **kw):
    """Write :func:`map_figure` of `table` to `path`."""
    save(map_figure(table, **kw), path)


# -- sweeps (issue 6) ------------------------------------------------------------

__all__ += ["sweep_family_figure", "sweep_spread_figure", "plot_sweep"]


def _families(res):
    """{derivative: [(value, variant index), ...]} of the one-derivative variants."""
    fam = {}
    for i, (_label, ov) in enumerate(res.definition.get("variants", [])):
        if len(ov) == 1:
            name, coeffs = ov[0]
            fam.setdefault(name, []).append((float(coeffs[0]), i))
    return {k: sorted(v) for k, v in fam.items()}


def sweep_family_figure(res, title=None):
    """Non-recovery boundary family: one boundary per value of each varied derivative.

    As paper Fig. 7 draws one boundary per speed, this draws one per value of
    the derivative (colour = value), in one panel per derivative varied.

    Parameters
    ----------
    res : spiralctl.sweep.SweepResult
        A sweep of one-derivative variants (:func:`spiralctl.sweep.variants_vary`).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib import cm, colors

    from .sweep import boundary

    fam = _families(res)
    if not fam:
        raise ValueError("no one-derivative variants in this sweep")
    Vs = np.unique(res.V)
    fig, axes = plt.subplots(1, len(fam), figsize=(7.5 * len(fam), 6), layout="constrained",
                             squeeze=False)
    styles = ("-", "--", ":", "-.")
    for ax, (name, members) in zip(axes[0], fam.items()):
        vals = np.array([v for v, _ in members])
        norm = colors.Normalize(vals.min(), vals.max() if vals.max() > vals.min()
                                else vals.min() + 1)
        cmap = plt.get_cmap("viridis")
        for kV, V in enumerate(Vs):
            for v, i in members:
                g, pb = boundary(res, i, V)
                sel = res.variant == i
                phis = np.unique(res.phi[sel]) * DEG
                dp = np.diff(phis).min() if phis.size > 1 else 1.0
                ax.step(pb * DEG - dp / 2, g * DEG, where="mid", color=cmap(norm(v)), lw=1.8,
                        ls=styles[kV % 4])
        if Vs.size > 1:
            for kV, V in enumerate(Vs):
                ax.plot([], [], color="k", ls=styles[kV % 4], label=f"V = {V:g} m/s")
            ax.legend(fontsize="small", loc="upper right")
        fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax,
                     label=f"{name} [1/rad] (constant term)")
        ax.set_xlabel(r"initial bank angle $\phi_0$ [deg]")
        ax.set_ylabel(r"initial flight-path angle $\gamma_0$ [deg]")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"boundary of non-recovery for {len(members)} values of {name}")
    if title is None:
        crit = res.definition.get("criterion", {})
        T = float(crit.get("T", "20.0"))
        title = (f"Sensitivity of the non-recovery boundary, Eq. (21), to the derivatives "
                 f"(style of paper Fig. 7)\nV = {', '.join(f'{v:g}' for v in Vs)} m/s, "
                 f"T = {T:g} s; the domain lies to the right of each curve")
    fig.suptitle(title)
    return fig


def sweep_spread_figure(res, title=None, percentiles=(10, 50, 90)):
    """Fraction of the variants recovered over (phi0, gamma0), with boundary percentiles.

    Parameters
    ----------
    res : spiralctl.sweep.SweepResult
        E.g. a Monte Carlo sweep (:func:`spiralctl.sweep.variants_monte_carlo`).
    title : str, optional
    percentiles : tuple of float
        Percentiles over the variants of the boundary bank drawn at each gamma0 [%].

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .sweep import boundary, fraction_recovered

    Vs = np.unique(res.V)
    fig, axes = plt.subplots(1, Vs.size, figsize=(8 * Vs.size, 6), layout="constrained",
                             squeeze=False)
    nv = len(res.labels)
    for ax, V in zip(axes[0], Vs):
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
                ax.step(np.nanpercentile(bs, q, axis=0) - dp / 2, gd, where="mid",
                        color="k", lw=1.6, ls=ls,
                        label=f"boundary, {q:g}th percentile of the variants")
        ax.legend(fontsize="small", loc="upper right")
        ax.set_xlabel(r"initial bank angle $\phi_0$ [deg]")
        ax.set_ylabel(r"initial flight-path angle $\gamma_0$ [deg]")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"V = {V:g} m/s")
    if title is None:
        crit = res.definition.get("criterion", {})
        T = float(crit.get("T", "20.0"))
        title = (f"Recovery by elevator only, Eq. (21), over {nv} variants: fraction "
                 f"recovered\n(of the variants with a trim and a verdict), T = {T:g} s; "
                 "grey: no variant trims")
    fig.suptitle(title)
    return fig


def plot_sweep(res, path, kind="spread", **kw):
    """Write :func:`sweep_family_figure` (``kind="family"``) or
    :func:`sweep_spread_figure` (``kind="spread"``) of `res` to `path`."""
    fig = sweep_family_figure(res, **kw) if kind == "family" else sweep_spread_figure(res, **kw)
    save(fig, path)
