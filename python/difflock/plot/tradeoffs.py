"""Figs. 5.5/5.6: the controllers' trade-offs over their tuning sweeps, one scatter per
pair of metrics with each controller's lower-left front (the "tradeoffs" family).

difflock.plot.tradeoffs(rows) draws it from any runs.csv rows (difflock.sweep's, or
load_runs'); the study report draws it per road from sweeps/<road>/<controller>/runs.csv.
"""

from __future__ import annotations

import os
from pathlib import Path

from . import _common as C

# The six panels of Figs. 5.5/5.6 (x, y), both minimized.
PAIRS = (("t_sync_s", "v_loss_mps"), ("t_sync_s", "jerk_rms_mps3"),
         ("t_sync_s", "brake_impulse_Nms"), ("t_sync_s", "engine_impulse_Nms"),
         ("brake_impulse_Nms", "engine_impulse_Nms"), ("t_sync_s", "peak_brake_torque_Nm"))


def scatter_panel(a, groups: dict[str, list[dict]], xk: str, yk: str, colors, titles):
    """One trade-off scatter: every successful run of each group as a dot, and the group's
    lower-left Pareto front as a staircase (both metrics minimized)."""
    for name, rows in groups.items():
        ok = [r for r in C.successful(rows)
              if isinstance(r.get(xk), float) and isinstance(r.get(yk), float)]
        pts = [(r[xk], r[yk]) for r in ok]
        if not pts:
            continue
        a.scatter([p[0] for p in pts], [p[1] for p in pts], s=12, alpha=0.5,
                  color=colors.get(name), label=f"{titles.get(name, name)} ({len(pts)}/{len(rows)})")
        front = [pts[i] for i in C.pareto_2d(pts)]
        # Staircase through the front: the lower-left boundary of the scatter.
        xs, ys = [], []
        for i, (x, y) in enumerate(front):
            if i > 0:
                xs.append(x)
                ys.append(front[i - 1][1])
            xs.append(x)
            ys.append(y)
        a.plot(xs, ys, color=colors.get(name), lw=1.5)
    a.set_xlabel(C.METRIC_LABELS.get(xk, xk))
    a.set_ylabel(C.METRIC_LABELS.get(yk, yk))
    a.grid(True, alpha=0.3)


def draw(groups: dict[str, list[dict]], title: str):
    """The 2 x 3 panels of Figs. 5.5/5.6 for `groups` (controller -> its run rows)."""
    fig, ax = C.plt().subplots(2, 3, figsize=(14, 8))
    for a, (xk, yk) in zip(ax.ravel(), PAIRS):
        scatter_panel(a, groups, xk, yk, C.COLORS, C.CONTROLLER_TITLES)
    C.legend(ax.ravel()[0], fontsize=8, title="successful / all")
    fig.suptitle(title)
    return fig


def fig_tradeoffs(study: Path, road: str, out: Path) -> list[str]:
    """The study's Fig. 5.5 (split_mu) or 5.6 (gravel), saved to `out`; returns the notes."""
    groups, notes = {}, []
    for c in C.CONTROLLERS:
        try:
            groups[c] = C.load_runs(study / "sweeps" / road / c / "runs.csv")
        except C.MissingData as e:
            notes.append(f"{c}: {e}")
    if not groups:
        raise C.MissingData(f"no sweeps for {road}")
    fig = draw(groups, f"Controller trade-offs on the {C.ROAD_TITLES[road]} road (lines: lower-left fronts)")
    C.save(fig, out)
    for c, rows in groups.items():
        notes.append(f"{C.CONTROLLER_TITLES[c]}: {len(C.successful(rows))} of {len(rows)} runs synchronized")
    return notes


def tradeoffs(rows, *, title: str | None = None, out: str | os.PathLike | None = None):
    """Figs. 5.5/5.6 of the thesis from run rows: for each pair of metrics (PAIRS), every
    synchronized run as a dot and each controller's lower-left front; failed runs are left
    out (the legend counts them: successful / all).

    `rows` is a list of runs.csv rows as dicts (difflock.sweep's result, or
    difflock.plot.load_runs(path)); they are grouped by their "controller" value, LQR, MPC,
    SMC first. Fig. 5.5 is the rows of the three split-mu sweeps, Fig. 5.6 the gravel ones.
    Returns the matplotlib Figure; with `out`, also saves it there as PNG."""
    groups: dict[str, list[dict]] = {}
    for r in rows:
        r = C.normalize_row(r)
        groups.setdefault(str(r.get("controller", "")), []).append(r)
    if not groups:
        raise C.MissingData("difflock.plot.tradeoffs: no rows")
    order = [c for c in C.CONTROLLERS if c in groups] + [c for c in groups if c not in C.CONTROLLERS]
    groups = {c: groups[c] for c in order}
    if title is None:
        scenarios = sorted({str(r.get("scenario")) for g in groups.values() for r in g
                            if r.get("scenario") is not None})
        where = f" on {', '.join(scenarios)}" if scenarios else ""
        title = f"Controller trade-offs{where} (lines: lower-left fronts)"
    fig = draw(groups, title)
    if out is not None:
        C.save(fig, Path(out), close=False)
    return fig


def figures() -> list:
    """The report's figures of this family: (Figure, draw(study, out) -> notes)."""
    caption = "Each dot is one tuning; lines are the lower-left fronts; failures are left out."
    return [(C.Figure("fig5_5_split_mu", "Fig. 5.5: trade-offs on split-friction", caption),
             lambda study, out: fig_tradeoffs(study, "split_mu", out)),
            (C.Figure("fig5_6_gravel", "Fig. 5.6: trade-offs on gravel", caption),
             lambda study, out: fig_tradeoffs(study, "gravel", out))]
