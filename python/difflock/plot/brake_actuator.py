"""The brake-actuator sensitivity map (new, not in the thesis): t_sync of the SMC over
brake lag x dead time, failures marked.
"""

from __future__ import annotations

import math
from pathlib import Path

from . import _common as C


def fig_brake_actuator(study: Path, out: Path) -> list[str]:
    """Brake-actuator sensitivity: t_sync over brake lag x dead time (failures marked)."""
    try:
        manifest = C.load_json(study / "study.json").get("brake_actuator", {})
    except C.MissingData:
        manifest = {}
    plt = C.plt()
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.6))
    notes, drawn = [], 0
    for a, road in zip(ax, C.ROADS):
        try:
            rows = C.load_runs(study / "brake_actuator" / road / "runs.csv")
        except C.MissingData as e:
            notes.append(str(e))
            a.set_title(f"{C.ROAD_TITLES[road]}: no data")
            continue
        if not rows:
            continue
        lag_key = manifest.get("lag_key") or next((k for k in rows[0] if "lag" in k), None)
        dead_key = manifest.get("dead_time_key") or next((k for k in rows[0] if "dead" in k), None)
        if lag_key is None or dead_key is None or lag_key not in rows[0] or dead_key not in rows[0]:
            notes.append(f"{road}: cannot tell the lag and dead-time columns")
            continue
        lags = sorted({r[lag_key] for r in rows if isinstance(r[lag_key], float)})
        deads = sorted({r[dead_key] for r in rows if isinstance(r[dead_key], float)})
        grid = [[math.nan] * len(lags) for _ in deads]
        fails = []
        for r in rows:
            if not isinstance(r[lag_key], float) or not isinstance(r[dead_key], float):
                continue
            i, j = deads.index(r[dead_key]), lags.index(r[lag_key])
            if r.get("synchronized") is True and isinstance(r.get("t_sync_s"), float):
                grid[i][j] = r["t_sync_s"]
            else:
                fails.append((j, i))
        im = a.imshow(grid, origin="lower", aspect="auto", cmap="viridis",
                      extent=(-0.5, len(lags) - 0.5, -0.5, len(deads) - 0.5))
        for j, i in fails:
            a.text(j, i, "x", ha="center", va="center", color="red", fontsize=12, fontweight="bold")
        a.set_xticks(range(len(lags)), [f"{1e3 * x:.0f}" for x in lags])
        a.set_yticks(range(len(deads)), [f"{1e3 * x:.0f}" for x in deads])
        a.set_xlabel("brake lag [ms]")
        a.set_ylabel("brake dead time [ms]")
        a.set_title(f"{C.ROAD_TITLES[road]}: $t^\\Delta$ [s] (x: not synchronized)")
        fig.colorbar(im, ax=a)
        notes.append(f"{road}: {len(rows) - len(fails)} of {len(rows)} actuator settings synchronized")
        drawn += 1
    if drawn == 0:
        C.plt().close(fig)
        raise C.MissingData("no brake-actuator runs")
    C.save(fig, out)
    return notes


def figures() -> list:
    """The report's figures of this family: (Figure, draw(study, out) -> notes)."""
    return [(C.Figure("brake_actuator_map", "Brake-actuator sensitivity (new)",
                      "SMC, representative tuning: synchronization time over brake lag and dead time."),
             fig_brake_actuator)]
