"""What a person looks at after a campaign: statistics, four figures, one HTML page.

Statistics (`summarize`): failure rate by reason over every sample; landing error and
touchdown speed percentiles (50, 90, 99, max) and fuel mean / 99th percentile over the samples
that landed; the share of samples that fell back to P3 or released the guidance margins at
least once. Figures (closed loop): the horizontal landing dispersion with its 3-sigma
ellipse (the covariance ellipse ``d^T C^-1 d = 9``, which holds 98.9 % of a 2-D normal), the
fuel histogram, the trajectory fan (altitude against downrange) and the thrust envelope
(min-max and 5-95 % band of ``||T||`` against time, with rho1 and rho2).
"""

from __future__ import annotations

import base64
import html
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["campaign_figures", "summarize", "write_report"]

_PCT = (50, 90, 99)


def _stats(x: pd.Series) -> dict:
    x = x.dropna().to_numpy(float)
    if x.size == 0:
        return {}
    out = {f"p{p}": float(np.percentile(x, p)) for p in _PCT}
    out.update(mean=float(x.mean()), max=float(x.max()))
    return out


def summarize(frame: pd.DataFrame) -> dict:
    """Campaign statistics as plain data (JSON-ready)."""
    n = int(len(frame))
    if n == 0:
        return {"samples": 0}
    ok = frame[frame["success"].fillna(False).astype(bool)]
    reasons = frame.loc[~frame.index.isin(ok.index), "reason"].fillna("unknown")
    out: dict[str, Any] = {
        "samples": n,
        "succeeded": int(len(ok)),
        "failure_rate": float(1 - len(ok) / n),
        "failure_rate_by_reason": {k: float(v / n) for k, v in reasons.value_counts().items()},
        "status_counts": {k: int(v) for k, v in frame["status"].value_counts().items()},
    }
    # Closed loop: how often the guidance left its first choice (P4 within the margins).
    for col, key in (("fallbacks", "fallback_rate"), ("margin_releases", "margin_release_rate")):
        if col in frame:
            out[key] = float((frame[col].fillna(0) > 0).mean())
    if "wall_time" in frame:
        out["wall_time_per_sample"] = _stats(frame["wall_time"])
    for col in ("landing_error", "touchdown_speed", "max_violation", "fuel", "cost_gap"):
        if col in frame:
            out[col] = _stats(ok[col])
    if "fuel" in out and out["fuel"]:
        out["fuel"]["p99"] = float(np.percentile(ok["fuel"].dropna(), 99))
    return out


def _png(fig) -> str:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _ellipse(points: np.ndarray, k: float = 3.0) -> np.ndarray:
    """Boundary (2, 200) of ``d^T C^-1 d = k^2`` about the mean of ``points`` (n, 2)."""
    mu, C = points.mean(axis=0), np.cov(points.T)
    w, V = np.linalg.eigh(C)
    a = np.linspace(0, 2 * np.pi, 200)
    circle = np.vstack([np.cos(a), np.sin(a)])
    return mu[:, None] + k * V @ (np.sqrt(np.maximum(w, 0))[:, None] * circle)


def _stack(frame: pd.DataFrame, col: str) -> list[np.ndarray]:
    return [np.asarray(v, float) for v in frame[col] if v is not None and len(v)]


def campaign_figures(frame: pd.DataFrame, vehicle=None, target=(0.0, 0.0, 0.0)):
    """``[(caption, base64 PNG)]`` of a closed-loop campaign's rows."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    ok = frame[frame["success"].fillna(False).astype(bool)]
    figs = []
    ends = np.array([[v[-1] for v in (r2, r3)] for r2, r3 in zip(ok["traj_r2"], ok["traj_r3"])
                     if r2 is not None and len(r2)])  # fmt: skip
    if len(ends) >= 3:
        d = ends - np.asarray(target)[1:3]
        fig, ax = plt.subplots(figsize=(5.2, 4.6), layout="constrained")
        ax.plot(d[:, 1], d[:, 0], ".", ms=3, alpha=0.6, label=f"{len(d)} landings")
        e = _ellipse(d[:, ::-1])
        ax.plot(e[0], e[1], "r-", label="3-sigma ellipse")
        ax.plot(0, 0, "k+", ms=12, label="target")
        ax.set(xlabel="downrange r_3 - q_3 [m]", ylabel="crossrange r_2 - q_2 [m]",
               title="Landing dispersion")  # fmt: skip
        # one metre is one metre on both axes, with the box kept at full size: a dispersion
        # 100x wider downrange than crossrange (P3 fallbacks) used to squash it to a sliver
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=8)
        figs.append(("Landing scatter with the 3-sigma ellipse", _png(fig)))
    if len(ok):
        fuel = ok["fuel"].dropna().to_numpy(float)
        fig, ax = plt.subplots(figsize=(5.2, 3.6), layout="constrained")
        ax.hist(fuel, bins=max(10, int(np.sqrt(fuel.size))), color="C0", alpha=0.8)
        ax.axvline(fuel.mean(), color="k", label=f"mean {fuel.mean():.2f} kg")
        p99 = np.percentile(fuel, 99)
        ax.axvline(p99, color="r", ls="--", label=f"99th pct {p99:.2f} kg")
        ax.set(xlabel="propellant used [kg]", ylabel="samples", title="Fuel")
        ax.legend(fontsize=8)
        figs.append(("Fuel histogram", _png(fig)))
    if "traj_r1" in frame and len(frame):
        fig, ax = plt.subplots(figsize=(5.8, 4.0), layout="constrained")
        landed = frame["success"].fillna(False).astype(bool)
        for (_, row), good in list(zip(frame.iterrows(), landed))[:300]:
            if row["traj_r1"] is None or not len(row["traj_r1"]):
                continue
            ax.plot(row["traj_r3"], row["traj_r1"], "-", lw=0.5, alpha=0.35,
                    color="C0" if good else "C3")  # fmt: skip
        ax.plot([], [], "C0-", label="landed")
        ax.plot([], [], "C3-", label="not landed (to the last state)")
        ax.set(xlabel="downrange r_3 [m]", ylabel="altitude r_1 [m]", title="Trajectory fan")
        ax.legend(fontsize=8)
        figs.append(("Trajectory fan (the first 300 samples)", _png(fig)))
    ts, Ts = _stack(ok, "traj_t"), _stack(ok, "traj_thrust")
    if ts:
        grid = np.linspace(0, max(t[-1] for t in ts), 120)
        M = np.array([np.where(grid <= t[-1], np.interp(grid, t, T), np.nan)
                      for t, T in zip(ts, Ts)])  # fmt: skip
        alive = np.sum(np.isfinite(M), axis=0) > 0
        g, M = grid[alive], M[:, alive]
        fig, ax = plt.subplots(figsize=(5.8, 3.8), layout="constrained")
        ax.fill_between(g, np.nanmin(M, 0), np.nanmax(M, 0), alpha=0.25, label="min-max")
        ax.fill_between(g, np.nanpercentile(M, 5, 0), np.nanpercentile(M, 95, 0), alpha=0.5,
                        label="5-95 %")  # fmt: skip
        ax.plot(g, np.nanmedian(M, 0), "k-", lw=1, label="median")
        if vehicle is not None:
            for v, lab in ((vehicle.thrust_min, "rho1"), (vehicle.thrust_max, "rho2")):
                ax.axhline(v, color="r", ls=":", lw=1)
                ax.text(g[0], v, f" {lab}", va="bottom", fontsize=8, color="r")
        ax.set(xlabel="t [s]", ylabel="||T|| [N]", title="Thrust envelope")
        ax.legend(fontsize=8)
        figs.append(("Thrust envelope", _png(fig)))
    return figs


def _rows(summary: dict, prefix: str = "") -> list[tuple[str, str]]:
    out = []
    for k, v in summary.items():
        if isinstance(v, dict):
            out += _rows(v, f"{prefix}{k}.")
        else:
            out.append((prefix + k, f"{v:.6g}" if isinstance(v, float) else str(v)))
    return out


def write_report(frame: pd.DataFrame, out: str | Path, *, title: str, vehicle=None,
                 target=(0.0, 0.0, 0.0)) -> Path:  # fmt: skip
    """Write ``out/report/index.html`` (self-contained) and ``out/summary.json``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(frame)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    figs = campaign_figures(frame, vehicle, target) if "traj_t" in frame else []
    rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>"
                   for k, v in _rows(summary))  # fmt: skip
    imgs = "".join(
        f"<figure><img src='data:image/png;base64,{b}'><figcaption>{html.escape(c)}"
        "</figcaption></figure>"
        for c, b in figs
    )
    page = (
        f"<!doctype html><meta charset='utf-8'><title>{html.escape(title)}</title>"
        "<style>body{font-family:sans-serif;max-width:70em;margin:auto}"
        "td{padding:0 1em;font-family:monospace}figure{display:inline-block}</style>"
        f"<h1>{html.escape(title)}</h1><table>{rows}</table>{imgs}"
    )
    d = out / "report"
    d.mkdir(parents=True, exist_ok=True)
    path = d / "index.html"
    path.write_text(page)
    return path
