"""Figures shared by the studies and commands (matplotlib, headless-safe).

Every function returns a matplotlib Figure; callers save it with `OutputDir.savefig`.

Layouts are fixed in inches (`panel_grid`) or constrained (``layout="constrained"``), never
``tight_layout``: ``tight_layout`` lays the figure out by drawing it once more, and the report
of ``lander crosscheck`` draws dozens of figures (benchmarks/bench_main_job.py).
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from ocp.trajectory import Trajectory  # noqa: E402

__all__ = [
    "bars_figure",
    "controls_figure",
    "costate_label",
    "floor_span",
    "line_styles",
    "mission_plane",
    "panel_grid",
    "panel_title",
    "series_figure",
    "states_figure",
]


def panel_grid(rows: int, cols: int, *, panel: tuple[float, float] = (2.6, 1.5),
               title: bool = True, left: float = 0.6, bottom: float = 0.45):  # fmt: skip
    """A figure of ``rows x cols`` axes with margins fixed in inches (no layout pass).

    ``panel`` is one axes' (width, height) [in]; room is left for small tick labels, a
    panel title and an x label per panel, and a figure title when ``title``. One draw at
    ``savefig`` then renders it: no ``tight_layout`` and no ``bbox_inches="tight"``.
    """
    gap_w, gap_h = 0.55, 0.6  # between panels: y tick labels; x label + next panel's title
    top = 0.55 if title else 0.3
    right = 0.15
    width = left + right + cols * panel[0] + (cols - 1) * gap_w
    height = bottom + top + rows * panel[1] + (rows - 1) * gap_h
    fig, axes = plt.subplots(rows, cols, figsize=(width, height), squeeze=False)
    fig.subplots_adjust(
        left=left / width, right=1 - right / width, bottom=bottom / height,
        top=1 - top / height, wspace=gap_w / panel[0], hspace=gap_h / panel[1],
    )  # fmt: skip
    for ax in axes.flat:
        ax.tick_params(labelsize=7)
        # at most ~5 ticks per axis: matplotlib creates every tick as artists at draw time
        ax.xaxis.set_major_locator(MaxNLocator(4))
        ax.yaxis.set_major_locator(MaxNLocator(4))
        # axis labels at fixed offsets [in]: automatic ones measure every tick label
        ax.xaxis.set_label_coords(0.5, -0.32 / panel[1])
        ax.yaxis.set_label_coords(-0.5 / panel[0], 0.5)
    return fig, axes


def panel_title(ax, text: str, fontsize: float = 9, loc: str = "right") -> None:
    """A panel title at a fixed height: an automatic one measures the axes at every draw.

    Right-aligned by default, clear of the y axis' offset text (``1e-5``) on the left.
    """
    ax.set_title(text, fontsize=fontsize, y=1.0, pad=3, loc=loc)


def _label(names, units, i, prefix):
    name = names[i] if names else f"{prefix}{i}"
    unit = units[i] if units else ""
    return f"{name} [{unit}]" if unit else name


def costate_label(names, units, i) -> str:
    """``p_<state> [J/<unit>]``: a costate is dV/dx, J standing for the cost's own unit."""
    name = names[i] if names else f"x{i}"
    unit = units[i] if units else ""
    return f"p_{name} [J/{unit}]" if unit and unit != "-" else f"p_{name} [J]"


# Line styles and markers told apart where two solutions overlap to plotting accuracy (as a
# correct crosscheck's do): the first solid and widest, later ones thinner, dashed or dotted,
# with sparse markers at staggered nodes, so every legend entry stays visible.
_DASHES = ("-", "--", ":", "-.")
_MARKERS = (None, "o", "s", "^", "v", "D")


def line_styles(labels, linestyles: dict[str, str] | None = None) -> dict[str, dict]:
    """Matplotlib keyword arguments per label: distinct width, dash, marker and marker nodes.

    ``linestyles`` fixes the dash of some labels (the report draws indirect solutions solid
    and costates recovered from duals dashed); the other properties still differ per label.
    """
    linestyles = linestyles or {}
    out = {}
    for k, label in enumerate(labels):
        marker = _MARKERS[k % len(_MARKERS)]
        out[label] = {
            "ls": linestyles.get(label, _DASHES[k % len(_DASHES)]),
            "lw": max(2.4 - 0.6 * k, 0.9),
            "marker": marker,
            "ms": 3.5,
            "markevery": (0.03 * k, 0.12) if marker else None,
            "label": label,
        }
    return out


def floor_span(ax, scale: float, relative: float = 1e-9) -> None:
    """Keep the y range at least ``relative * scale`` wide, with no offset text.

    Round-off (a costate component that is zero to 1e-15) would otherwise be autoscaled
    until its noise fills the panel and looks like a disagreement between methods.
    """
    ax.ticklabel_format(axis="y", useOffset=False)
    lo, hi = ax.get_ylim()
    floor = relative * scale
    if np.isfinite(floor) and floor > 0 and hi - lo < floor:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - floor / 2, mid + floor / 2)


def states_figure(
    trajs: dict[str, Trajectory],
    title: str,
    *,
    reference: Trajectory | None = None,
    field: str = "x",
    styles: dict[str, str] | None = None,
    reuse=None,
):
    """One panel per state, one line per labelled trajectory (and a dashed reference).

    ``field="costate"`` plots the costates instead (panel titles ``p_<state> [J/<unit>]``,
    J the cost's unit); ``styles`` fixes the line style (dash) of some labels, and every
    label gets its own width and markers (`line_styles`), so solutions that agree stay
    distinguishable. The y range is kept above round-off (`floor_span`). ``reuse``: a figure
    an earlier call returned for as many states, already saved; it is redrawn in place
    (lines, legend and titles replaced), which skips creating its axes and tick artists again.
    """
    first = next(iter(trajs.values()))
    n = first.n_x
    cols = 4 if n > 4 else n
    rows = int(np.ceil(n / cols))
    kwargs = line_styles(list(trajs), styles)
    if reuse is not None and len(reuse.axes) == rows * cols:
        fig, axes = reuse, np.array(reuse.axes).reshape(rows, cols)
        for ax in axes.flat[:n]:
            for artist in [*ax.lines, *([ax.legend_] if ax.legend_ else [])]:
                artist.remove()
            ax.set_prop_cycle(None)  # the same colours as a new figure
    else:
        fig, axes = panel_grid(rows, cols)
    scale = max(float(np.max(np.abs(getattr(tr, field)), initial=0.0)) for tr in trajs.values())
    for i, ax in enumerate(axes.flat):
        if i >= n:
            ax.axis("off")
            continue
        for label, tr in trajs.items():
            ax.plot(tr.t, getattr(tr, field)[i], **kwargs[label])
        if reference is not None:
            ax.plot(reference.t, getattr(reference, field)[i], "k--", lw=1, label="reference")
        ax.relim()
        ax.autoscale_view()
        floor_span(ax, scale)
        if field == "x":
            name = _label(first.state_names, first.state_units, i, "x")
        else:
            name = costate_label(first.state_names, first.state_units, i)
        panel_title(ax, name)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    return fig


def controls_figure(trajs: dict[str, Trajectory], title: str, *, lower=None, upper=None,
                    hold: bool = True):  # fmt: skip
    """One panel per control, with the control box dotted when given.

    ``hold``: the controls are held over each step (drawn as steps); otherwise they are node
    values of a continuous control (collocation, shooting), drawn as lines with `line_styles`.
    """
    first = next(iter(trajs.values()))
    n = first.n_u
    fig, axes = panel_grid(1, n, panel=(3.4, 1.9))
    kwargs = line_styles(list(trajs))
    for i, ax in enumerate(axes.flat):
        for label, tr in trajs.items():
            if hold:
                ax.step(tr.t, tr.u[i], where="post", label=label)
            else:
                ax.plot(tr.t, tr.u[i], **kwargs[label])
        for bound in (lower, upper):
            if bound is not None and np.isfinite(bound[i]):
                ax.axhline(bound[i], color="k", ls=":", lw=1)
        panel_title(ax, _label(first.control_names, first.control_units, i, "u"))
        ax.set_xlabel("t [s]", fontsize=8)
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    return fig


def mission_plane(
    trajs: dict[str, Trajectory],
    title: str,
    *,
    ix: int = 0,
    iz: int = 1,
    itheta: int | None = 4,
    altitude_offset: float = 0.0,
    arrows: int = 12,
    ground: float | None = 0.0,
    circle: tuple[float, float, float] | None = None,
):
    """Horizontal vs vertical position with body-axis arrows (thrust direction) along the path.

    The thrust of the planar lander points along (-sin theta, cos theta) in the (p_x, p_z) plane.
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.5), layout="constrained")
    for label, tr in trajs.items():
        px, pz = tr.x[ix], tr.x[iz] + altitude_offset
        (line,) = ax.plot(px, pz, label=label)
        if itheta is not None and arrows:
            k = np.linspace(0, tr.t.size - 1, arrows).astype(int)
            th = tr.x[itheta, k]
            span = max(np.ptp(px), np.ptp(pz), 1.0)
            ax.quiver(
                px[k], pz[k], -np.sin(th), np.cos(th), color=line.get_color(),
                angles="xy", scale_units="xy", scale=12 / span, width=0.004, alpha=0.7,
            )  # fmt: skip
    if ground is not None:
        ax.axhline(ground, color="saddlebrown", lw=2, label="ground")
    if circle is not None:
        cx, cz, r = circle
        a = np.linspace(0, np.pi, 100)
        ax.plot(cx + r * np.cos(a), cz + r * np.sin(a), "k:", label="platform")
    ax.set_xlabel("p_x [m]")
    ax.set_ylabel("p_z [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return fig


def series_figure(x, series: dict[str, np.ndarray], title: str, *, xlabel: str, ylabel: str,
                  logy: bool = False, marker: str = "o"):  # fmt: skip
    """Several y-series against one x."""
    fig, ax = plt.subplots(figsize=(5.5, 3.6), layout="constrained")
    for label, y in series.items():
        ax.plot(x, y, marker=marker, ms=3, label=label)
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return fig


def bars_figure(groups: list[str], metrics: dict[str, list[float]], title: str, *,
                logy: bool = True):  # fmt: skip
    """Grouped bars: one group per entry of ``groups``, one bar per metric."""
    fig, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    width = 0.8 / max(len(metrics), 1)
    xs = np.arange(len(groups))
    for k, (label, values) in enumerate(metrics.items()):
        ax.bar(xs + k * width, values, width, label=label)
    ax.set_xticks(xs + width * (len(metrics) - 1) / 2, groups, rotation=20, fontsize=8)
    if logy:
        ax.set_yscale("log")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    ax.set_title(title)
    return fig


_LAW_COLOURS = {
    "upper": "tab:red",
    "lower": "tab:blue",
    "interior": "tab:gray",
    "singular": "tab:orange",
    "boundary": "tab:green",
}


def arcs_figure(structures: dict, title: str):
    """The arc structures (`indirect.ArcStructure`) side by side, one row per channel each.

    Bars coloured by law (upper, lower, interior, singular, boundary), touch points as
    black diamonds: the structure read off each direct solution against the solved one.
    """
    rows = [(label, i) for label, s in structures.items() for i in range(len(s.arcs[0].controls))]
    fig, ax = plt.subplots(figsize=(7, 0.45 * len(rows) + 1.2))
    for r, (label, i) in enumerate(rows):
        s = structures[label]
        for arc in s.arcs:
            law = arc.controls[i]
            ax.barh(r, arc.duration, left=arc.t_start, color=_LAW_COLOURS[law], height=0.6)
        for tp in s.touch_points:
            ax.plot(tp.t, r, "kD", ms=5)
    ax.set_yticks(range(len(rows)))
    names = {label: s.control_names for label, s in structures.items()}
    ax.set_yticklabels([f"{label}: {names[label][i] if names[label] else f'u{i}'}"
                        for label, i in rows], fontsize=7)  # fmt: skip
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in _LAW_COLOURS.values()]
    ax.legend(handles, list(_LAW_COLOURS), fontsize=7, ncol=5, loc="upper center",
              bbox_to_anchor=(0.5, -0.4))  # fmt: skip
    ax.set_xlabel("t [s]")
    ax.set_title(title, fontsize=9, wrap=True)  # the report's long titles: not clipped
    fig.tight_layout()
    return fig
