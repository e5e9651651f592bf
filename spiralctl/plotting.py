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

__all__ = ["plot_response", "response_figure", "save"]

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
    fig = plt.figure(figsize=(15, 11), layout="constrained")
    gs = fig.add_gridspec(5, 4)
    axes = [fig.add_subplot(gs[i // 2, i % 2]) for i in range(len(_RECOVERY_PANELS))]
    for ax, (name, unit, get) in zip(axes, _RECOVERY_PANELS):
        for resp, lab in zip(responses, labels):
            ax.plot(resp.t, get(resp), label=lab)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(True, alpha=0.3)
    if alpha_stall is not None:
        axes[2].axhline(alpha_stall * DEG, color="k", ls="--", lw=0.8, label="alpha_stall")
    axes[1].axhline(0.0, color="k", lw=0.5)
    for ax in axes[-2:]:
        ax.set_xlabel("time t [s]")
    axes[0].legend(fontsize="small")
    ax3 = fig.add_subplot(gs[:, 2:], projection="3d")
    for resp, lab in zip(responses, labels):
        n, e, h = resp.position
        ax3.plot(e, n, h, label=lab)
        ax3.scatter([e[0]], [n[0]], [h[0]], color="k", s=12)
    ax3.set_xlabel("east [m]")
    ax3.set_ylabel("north [m]")
    ax3.set_zlabel("height [m]")
    ax3.set_title("flight paths (cf. paper Fig. 2)")
    ax3.legend(fontsize="small")
    if title:
        fig.suptitle(title)
    return fig


def plot_recovery(responses, labels, path, **kw):
    """Write :func:`recovery_figure` to `path`."""
    save(recovery_figure(responses, labels, **kw), path)


__all__ += ["recovery_figure", "plot_recovery"]
