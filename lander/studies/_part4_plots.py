"""Figures of the Part IV study (the report's Figs. 22-27), drawn from `Part4Data`."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

STYLE = {
    "lin_pub": dict(color="tab:blue", ls="-", label="(1) LQR, linear plant (as published)"),
    "nl_pub": dict(color="tab:red", ls="-", label="(2) LQR, nonlinear plant (as published)"),
    "lin_der": dict(color="tab:blue", ls=":", label="(1) LQR, linear plant (derived)"),
    "nl_der": dict(color="tab:orange", ls="--", label="(2) LQR, nonlinear plant (derived)"),
    "pmp": dict(color="k", ls="-", lw=1.8, label="(3) nonlinear PMP (collocation)"),
}


def _series(d):
    return {
        "lin_pub": d.lqr_linear["published"],
        "nl_pub": d.lqr_nonlinear["published"],
        "lin_der": d.lqr_linear["derived"],
        "nl_der": d.lqr_nonlinear["derived"],
        "pmp": d.pmp,
    }


def states(d, out):
    names = d.pmp.trajectory.state_names
    units = d.pmp.trajectory.state_units
    fig, axes = plt.subplots(4, 2, figsize=(11, 10), sharex=True)
    for key, sc in _series(d).items():
        tr = sc.trajectory
        for i, ax in enumerate(axes.flat[:7]):
            ax.plot(tr.t, tr.x[i], **STYLE[key])
    for i, ax in enumerate(axes.flat[:7]):
        ax.set_ylabel(f"{names[i]} [{units[i]}]")
        ax.grid(alpha=0.3)
    axes.flat[7].axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    axes.flat[7].legend(handles, labels, loc="center", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("Part IV: states (hover-deviation coordinates)")
    return out.savefig(fig, "part4_states.png")


def mission_plane(d, out):
    fig, ax = plt.subplots(figsize=(7, 6))
    for key, sc in _series(d).items():
        if key == "lin_der":
            continue
        tr = sc.trajectory
        px, pz, th = tr.x[0], tr.x[1], tr.x[4]
        ax.plot(px, pz, **STYLE[key])
        k = np.linspace(0, tr.t.size - 1, 9).astype(int)
        # thrust axis: the EOM accelerate along (-sin theta, cos theta)
        ax.quiver(
            px[k],
            pz[k],
            -np.sin(th[k]),
            np.cos(th[k]),
            color=STYLE[key]["color"],
            angles="xy",
            scale=30,
            width=0.003,
            alpha=0.8,
        )
    ax.plot(*d.pmp.trajectory.x[:2, 0], "go", label="x0")
    ax.set_xlabel("p_x [m]")
    ax.set_ylabel("p_z [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Part IV: mission plane with attitude (thrust-axis) arrows")
    return out.savefig(fig, "part4_mission_plane.png")


def controls(d, out):
    fig, axes = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for key, sc in _series(d).items():
        tr = sc.trajectory
        for i, ax in enumerate(axes):
            ax.plot(tr.t, tr.u[i], **STYLE[key])
    axes[0].set_ylabel("dT [N]")
    axes[1].set_ylabel("tau [N m]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("Part IV: thrust increment and torque")
    return out.savefig(fig, "part4_controls.png")


def costs(d, out, report):
    s = _series(d)
    keys = ["lin_pub", "nl_pub", "lin_der", "nl_der", "pmp"]
    labels = ["(1) pub", "(2) pub", "(1) der", "(2) der", "(3) PMP"]
    colors = [STYLE[k]["color"] for k in keys]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    x = np.arange(len(keys))
    axes[0].bar(x, [s[k].effort for k in keys], color=colors)
    rep = [
        report["effort_lqr_linear"],
        report["effort_lqr_nonlinear"],
        None,
        None,
        report["effort_pmp"],
    ]
    for xi, r in zip(x, rep):
        if r is not None:
            axes[0].plot(xi, r, "k_", ms=30, mew=2)
    axes[0].plot([], [], "k_", ms=15, mew=2, label="report")
    axes[0].legend()
    axes[0].set_title("control effort  integral u^T R u dt")
    axes[1].bar(x, [s[k].total_cost for k in keys], color=colors)
    axes[1].set_title("total cost J")
    for ax in axes:
        ax.set_xticks(x, labels)
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle("Part IV: effort and total cost (pub = as published, der = derived by AD)")
    return out.savefig(fig, "part4_costs.png")


def pitch(d, out):
    p = d.pitch
    th = np.array(p["theta0"])
    ok = np.array([e is not None for e in p["pmp"]])
    e_pmp = np.array([e if e is not None else np.nan for e in p["pmp"]], float)
    e_pub = np.array(p["lqr_nonlinear_published"])
    e_der = np.array(p["lqr_nonlinear_derived"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    axes[0].plot(th, e_pub, "o-", color=STYLE["nl_pub"]["color"], label="LQR nonlin (published)")
    axes[0].plot(th, e_der, "s--", color=STYLE["nl_der"]["color"], label="LQR nonlin (derived)")
    axes[0].plot(th[ok], e_pmp[ok], "k^-", label="PMP")
    axes[0].set_ylabel("control effort")
    axes[1].plot(
        th[ok], 100 * (1 - e_pmp[ok] / e_pub[ok]), "o-", color="tab:red", label="vs LQR (published)"
    )
    axes[1].plot(
        th[ok],
        100 * (1 - e_pmp[ok] / e_der[ok]),
        "s--",
        color="tab:orange",
        label="vs LQR (derived)",
    )
    axes[1].axhline(0, color="k", lw=0.5)
    axes[1].set_ylabel("PMP effort saving [%]")
    for ax in axes:
        ax.set_xlabel("initial pitch theta0 [rad]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Part IV: effort and PMP saving versus initial pitch")
    return out.savefig(fig, "part4_pitch_sweep.png")


def hamiltonian(d, out, report):
    s = _series(d)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for key in ("lin_pub", "nl_pub", "nl_der", "pmp"):
        sc = s[key]
        axes[0].plot(sc.trajectory.t, sc.hamiltonian, **STYLE[key])
    axes[0].axhline(
        report["hamiltonian"], color="gray", ls=":", label=f"report H = {report['hamiltonian']:g}"
    )
    axes[0].set_ylabel("H")
    axes[0].legend(fontsize=7)
    pmp = s["pmp"]
    axes[1].semilogy(pmp.trajectory.t, np.abs(pmp.hamiltonian - pmp.hamiltonian[-1]) + 1e-16, "k-")
    axes[1].set_ylabel("|H(t) - H(tf)|, PMP")
    for ax in axes:
        ax.set_xlabel("t [s]")
        ax.grid(alpha=0.3)
    fig.suptitle("Part IV: Hamiltonian along the three scenarios")
    return out.savefig(fig, "part4_hamiltonian.png")


def make_figures(d, out, report) -> list:
    return [
        states(d, out),
        mission_plane(d, out),
        controls(d, out),
        costs(d, out, report),
        pitch(d, out),
        hamiltonian(d, out, report),
    ]
