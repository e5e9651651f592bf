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
           "plot_linear_comparison"]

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
