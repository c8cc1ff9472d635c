"""What every figure family shares: the study's names and colours, loading of runs.csv,
trace.csv, metrics.json and config.toml, the Pareto rule, and saving a figure.

Loading functions take plain paths and return plain values (floats, bools, None for an
empty cell); a missing file raises MissingData, which the report lists instead of
crashing on a partial study.
"""

from __future__ import annotations

import csv
import json
import math
import os
import statistics
from dataclasses import dataclass, field
from pathlib import Path

ROADS = ("split_mu", "gravel")
ROAD_TITLES = {"split_mu": "split-friction uphill", "gravel": "gravel uphill"}
CONTROLLERS = ("lqr", "mpc", "smc")
CONTROLLER_TITLES = {"lqr": "LQR", "mpc": "MPC", "smc": "SMC"}
COLORS = {"lqr": "tab:blue", "mpc": "tab:orange", "smc": "tab:green",
          "zero": "tab:red", "driver_hold": "tab:purple", "free": "tab:green",
          "limit_only": "tab:brown"}
ENGINE_MODES = ("zero", "driver_hold", "free", "limit_only")
MODE_TITLES = {"zero": "zero", "driver_hold": "driver hold", "free": "free (SMC)",
               "limit_only": "limit only"}
METRIC_LABELS = {
    "t_sync_s": "synchronization time $t^\\Delta$ [s]",
    "v_loss_mps": "velocity loss $v^\\Delta$ [m/s]",
    "jerk_rms_mps3": "RMS jerk $j^{RMS}$ [m/s$^3$]",
    "brake_impulse_Nms": "brake impulse $u_b^{tot}$ [N m s]",
    "engine_impulse_Nms": "engine impulse $u_e^{tot}$ [N m s]",
    "peak_brake_torque_Nm": "peak brake torque [N m]",
}
# Engagement window defaults of DESIGN.md section 3.6, used only when a run's config.toml
# does not state the window.
DEFAULT_WINDOW = (0.2, 1.5)
DEFAULT_RADIUS_M = 0.5


class MissingData(Exception):
    """A figure or finding cannot be made because part of the study is absent."""


def parse_cell(text: str):
    if text == "":
        return None
    if text == "true":
        return True
    if text == "false":
        return False
    try:
        return float(text)
    except ValueError:
        return text


def load_runs(path: Path) -> list[dict]:
    """Rows of a runs.csv as dicts with floats, bools and None for empty cells."""
    path = Path(path)
    if not path.is_file():
        raise MissingData(f"{path} not found")
    with path.open(newline="") as f:
        return [{k: parse_cell(v) for k, v in row.items()} for row in csv.DictReader(f)]


def load_trace(path: Path) -> dict[str, list[float]]:
    """Columns of a trace.csv as lists of floats (non-numeric cells become NaN)."""
    path = Path(path)
    if not path.is_file():
        raise MissingData(f"{path} not found")
    with path.open(newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if not header:
            raise MissingData(f"{path} is empty")
        cols: dict[str, list[float]] = {h: [] for h in header}
        for row in reader:
            for h, v in zip(header, row):
                try:
                    cols[h].append(float(v))
                except ValueError:
                    cols[h].append(math.nan)
    return cols


def load_json(path: Path):
    path = Path(path)
    if not path.is_file():
        raise MissingData(f"{path} not found")
    with path.open() as f:
        return json.load(f)


def load_toml(path: Path) -> dict:
    try:
        import tomllib
    except ImportError:  # Python < 3.11: config.toml is optional
        return {}
    path = Path(path)
    if not path.is_file():
        return {}
    with path.open("rb") as f:
        return tomllib.load(f)


def successful(rows: list[dict]) -> list[dict]:
    return [r for r in rows if r.get("synchronized") is True]


def values(rows: list[dict], key: str) -> list[float]:
    out = []
    for r in rows:
        v = r.get(key)
        if isinstance(v, float) and math.isfinite(v):
            out.append(v)
    return out


def median_of(rows: list[dict], key: str) -> float:
    v = values(successful(rows), key)
    if not v:
        raise MissingData(f"no successful run with {key}")
    return statistics.median(v)


def pareto_2d(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the lower-left non-dominated points, by x then y ascending (both
    minimized; duplicates all kept), the same rule as difflock::study::pareto_front_2d."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1], i))
    front, best_y, g = [], math.inf, 0
    while g < len(order):
        gx, gy = points[order[g]]
        end = g
        while end < len(order) and points[order[end]][0] == gx:
            end += 1
        if gy < best_y:
            j = g
            while j < end and points[order[j]][1] == gy:
                front.append(order[j])
                j += 1
            best_y = gy
        g = end
    return front


def find_value(table: dict, names: list[str], contains: list[str] = ()):
    """First number in a nested TOML dict whose key is one of `names`, else one whose key
    contains every word of `contains`."""
    stack = [table]
    found = None
    while stack:
        t = stack.pop()
        for k, v in t.items():
            if isinstance(v, dict):
                stack.append(v)
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                if k in names:
                    return float(v)
                if contains and found is None and all(w in k for w in contains):
                    found = float(v)
    return found


# ----------------------------------------------------------------------------- figures

@dataclass
class Figure:
    """One figure of the study report: what it is, and where it went or why it is absent."""
    name: str            # file stem, e.g. "fig5_5_split_mu"
    title: str
    caption: str
    path: Path | None = None
    missing: str = ""    # why it could not be made
    notes: list[str] = field(default_factory=list)


def plt():
    """matplotlib.pyplot, leaving the backend alone (the report selects Agg; a notebook
    keeps its own)."""
    import matplotlib.pyplot as pyplot
    return pyplot


def legend(ax, **kw):
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def save(fig, out: Path, close: bool = True, tight: bool = True) -> Path:
    """Writes `fig` as PNG to `out` (tight layout, 110 dpi) through a temporary file and a
    rename, like every file difflock writes: an interrupted report leaves the previous figure
    or none, never a truncated PNG. `close` releases the figure afterwards (the report);
    the public functions keep it open for the caller. `tight=False` keeps a layout the
    figure set itself (e.g. a colorbar shared by several axes)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if tight:
        fig.tight_layout()
    tmp = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    try:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
        if close:
            plt().close(fig)
    return out


def normalize_row(row: dict) -> dict:
    """A run row as load_runs gives it, from a runs.csv row of any source (difflock.sweep,
    pandas, csv.DictReader): text cells parsed like runs.csv, integers and numpy scalars as
    float, booleans kept. Idempotent on load_runs' rows."""
    out = {}
    for k, v in row.items():
        if isinstance(v, str):
            v = parse_cell(v)
        elif isinstance(v, bool) or v is None:
            pass
        elif hasattr(v, "item") and not hasattr(v, "__len__"):  # a numpy scalar
            v = v.item()
            v = v if isinstance(v, (bool, str)) else float(v)
        elif isinstance(v, (int, float)):
            v = float(v)
        out[k] = v
    return out
