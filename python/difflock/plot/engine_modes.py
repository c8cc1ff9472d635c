"""Fig. 5.7: the SMC's engine-torque modes on both roads (trade-off scatters with fronts).
"""

from __future__ import annotations

from pathlib import Path

from . import _common as C
from .tradeoffs import scatter_panel


def fig_engine_modes(study: Path, out: Path) -> list[str]:
    """Fig. 5.7: SMC engine-torque modes, t_sync vs v_loss and brake vs engine impulse."""
    plt = C.plt()
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    notes, drawn = [], 0
    for row, road in enumerate(C.ROADS):
        groups = {}
        for m in C.ENGINE_MODES:
            try:
                groups[m] = C.load_runs(study / "engine_modes" / road / m / "runs.csv")
            except C.MissingData as e:
                notes.append(f"{road}/{m}: {e}")
        if not groups:
            continue
        drawn += 1
        scatter_panel(ax[row, 0], groups, "t_sync_s", "v_loss_mps", C.COLORS, C.MODE_TITLES)
        scatter_panel(ax[row, 1], groups, "brake_impulse_Nms", "engine_impulse_Nms", C.COLORS, C.MODE_TITLES)
        ax[row, 0].set_title(f"({'ab'[row]}) {C.ROAD_TITLES[road]}")
        C.legend(ax[row, 0], fontsize=8)
    if drawn == 0:
        C.plt().close(fig)
        raise C.MissingData("no engine-mode runs")
    C.save(fig, out)
    return notes


def figures() -> list:
    """The report's figures of this family: (Figure, draw(study, out) -> notes)."""
    return [(C.Figure("fig5_7_engine_modes", "Fig. 5.7: engine-torque modes (SMC)",
                      "SMC with the engine torque zero, held at the driver's request, free, or limited "
                      "to the driver's request (the thesis's untested proposal)."),
             fig_engine_modes)]
