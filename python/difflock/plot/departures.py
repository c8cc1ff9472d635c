"""The departures table (each departure from the thesis switched on alone over the
printed-grid reproduction) and the grids' spans of nominal bandwidth, from study.json.
"""

from __future__ import annotations

import math
import statistics
from pathlib import Path

from . import _common as C


def _summ(rows: list[dict]) -> tuple[int, int, float, float]:
    ok = C.successful(rows)
    t = [r["t_sync_s"] for r in ok if isinstance(r.get("t_sync_s"), float)]
    v = [r["v_loss_mps"] for r in ok if isinstance(r.get("v_loss_mps"), float)]
    return (len(ok), len(rows), statistics.median(t) if t else math.nan,
            statistics.median(v) if v else math.nan)


def departures_table(study: Path) -> list[dict]:
    """One row per departure and sweep: its option and its measured effect (runs
    synchronized, median t_sync and v_loss of the synchronized runs, without -> with)."""
    try:
        manifest = C.load_json(study / "study.json")
    except C.MissingData:
        return []
    rows = []
    for d in manifest.get("departures", []):
        for p in d.get("pairs", []):
            try:
                a = _summ(C.load_runs(study / p["without"] / "runs.csv"))
                b = _summ(C.load_runs(study / p["with"] / "runs.csv"))
            except C.MissingData:
                continue
            rows.append({"name": d["name"], "option": d["option"], "thesis": d["thesis"],
                         "extension": d["extension"], "description": d["description"],
                         "road": p["road"], "controller": p["controller"], "without": a, "with": b})
    return rows


def grid_spans(study: Path) -> list[dict]:
    try:
        return C.load_json(study / "study.json").get("reproduction", {}).get("grids", [])
    except C.MissingData:
        return []
