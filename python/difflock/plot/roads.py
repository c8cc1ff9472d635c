"""Fig. 4.1: the friction of both roads along the left and right tracks.
"""

from __future__ import annotations

from pathlib import Path

from . import _common as C
from .traces import _representative


def fig_roads(study: Path, out: Path) -> list[str]:
    """Fig. 4.1: friction along the road seen by the left and right tracks."""
    plt = C.plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.4))
    drawn = 0
    notes = []
    for a, road in zip(ax, C.ROADS):
        trace = None
        for c in ("smc", "mpc", "lqr"):
            try:
                trace = _representative(study, road, c)[0]
                break
            except C.MissingData:
                continue
        if trace is None or "x" not in trace or "mu_1" not in trace:
            a.set_title(f"{C.ROAD_TITLES[road]}: no trace")
            notes.append(f"{road}: no representative trace with x and mu_1")
            continue
        a.plot(trace["x"], trace["mu_1"], label="left track (wheel 1)", color="tab:blue")
        if "mu_2" in trace:
            a.plot(trace["x"], trace["mu_2"], label="right track (wheel 2)", color="tab:orange")
        a.set_title(C.ROAD_TITLES[road])
        a.set_xlabel("position x [m]")
        a.set_ylabel(r"peak friction $\mu$")
        a.grid(True, alpha=0.3)
        a.legend()
        drawn += 1
    if drawn == 0:
        C.plt().close(fig)
        raise C.MissingData("no representative trace on either road")
    C.save(fig, out)
    return notes


def figures() -> list:
    """The report's figures of this family: (Figure, draw(study, out) -> notes)."""
    return [(C.Figure("fig4_1_roads", "Fig. 4.1: road friction",
                      "Peak friction seen by the left and right tracks along both roads."),
             fig_roads)]
