"""Figures of the robustness campaign and the actuator authority map (issue 16 items 4, 5).

    from difflock.plot.robustness import robustness_figures
    paths = robustness_figures(Path("difflock-study"), Path("difflock-study/figures"))

Reads what `difflock study` writes under DIR/robustness (src/difflock/study/robustness.hpp):
summary.csv (one row per brake class and controller variant: runs, activated,
synchronized, success_rate with its 95 % Wilson interval ci_lo/ci_hi, medians) and
authority.csv (one row per brake dead time x lag x rate limit cell: the rate of activated
runs synchronized within the time limit, its interval, meets). Pure: no state, only the two
PNG files written (through a temporary name and a rename, so an interrupted call leaves the
previous figure or none). Returns the paths written; a study without a robustness/
directory gives [].
"""

from __future__ import annotations

import csv
from pathlib import Path

from . import _common as C


def _rows(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _num(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return float("nan")


def campaign_figure(summary_csv: Path, out: Path) -> Path:
    """Success rate among activated runs with its 95 % interval, per variant and brake class."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = _rows(summary_csv)
    classes = list(dict.fromkeys(r["class"] for r in rows))
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    fig, ax = plt.subplots(figsize=(8.0, 0.32 * len(variants) * len(classes) + 1.5))
    height = 0.8 / max(1, len(classes))
    for c_i, cls in enumerate(classes):
        by_variant = {r["variant"]: r for r in rows if r["class"] == cls}
        ys, xs, lo, hi = [], [], [], []
        for v_i, v in enumerate(variants):
            r = by_variant.get(v)
            if r is None:
                continue
            rate = _num(r["success_rate"])
            ys.append(v_i + (c_i - (len(classes) - 1) / 2) * height)
            xs.append(rate)
            lo.append(max(0.0, rate - _num(r["ci_lo"])))
            hi.append(max(0.0, _num(r["ci_hi"]) - rate))
        ax.barh(ys, xs, height=height, xerr=[lo, hi], capsize=2, label=f"brakes: {cls}")
    ax.set_yticks(range(len(variants)), variants)
    ax.invert_yaxis()
    ax.set_xlim(0.0, 1.0)
    ax.axvline(0.95, color="k", lw=0.8, ls="--")
    ax.set_xlabel("synchronized / activated (95 % Wilson interval)")
    ax.set_title("Robustness campaign")
    ax.legend(loc="lower right", fontsize="small")
    return C.save(fig, out)


def authority_figure(authority_csv: Path, out: Path) -> Path:
    """Rate within the time limit over brake dead time x lag, one panel per rate limit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    rows = _rows(authority_csv)
    rates = sorted({_num(r["rate_limit_Nm_per_s"]) for r in rows})
    dead = sorted({_num(r["dead_time_s"]) for r in rows})
    lag = sorted({_num(r["lag_s"]) for r in rows})
    fig, axes = plt.subplots(1, len(rates), figsize=(4.2 * len(rates), 3.6), squeeze=False)
    image = None
    for ax, rl in zip(axes[0], rates):
        grid = np.full((len(dead), len(lag)), np.nan)
        meets = np.zeros_like(grid, dtype=bool)
        for r in rows:
            if _num(r["rate_limit_Nm_per_s"]) != rl:
                continue
            i, j = dead.index(_num(r["dead_time_s"])), lag.index(_num(r["lag_s"]))
            grid[i, j] = _num(r["rate"])
            meets[i, j] = r["meets"] == "true"
        image = ax.imshow(grid, origin="lower", vmin=0.0, vmax=1.0, cmap="viridis", aspect="auto")
        for i in range(len(dead)):
            for j in range(len(lag)):
                if np.isfinite(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:.2f}" + ("*" if meets[i, j] else ""),
                            ha="center", va="center", fontsize=7,
                            color="k" if grid[i, j] > 0.6 else "w")
        ax.set_xticks(range(len(lag)), [f"{x * 1e3:g}" for x in lag])
        ax.set_yticks(range(len(dead)), [f"{x * 1e3:g}" for x in dead])
        ax.set_xlabel("brake lag (ms)")
        ax.set_ylabel("brake dead time (ms)")
        ax.set_title(f"rate limit {rl / 1e3:g} kN m/s")
    if image is not None:
        fig.colorbar(image, ax=list(axes[0]), shrink=0.8, label="synchronized within limit")
    fig.suptitle("Actuator authority map (* meets the required rate)")
    return C.save(fig, out, tight=False)


def _cell(text: str, fmt: str) -> str:
    """A CSV number formatted for a table; an empty or NaN cell stays visibly '-'."""
    value = _num(text)
    return "-" if value != value else format(value, fmt)


def _rate_cell(r: dict) -> str:
    return (f"{_cell(r['success_rate'], '.3f')} [{_cell(r['ci_lo'], '.3f')}, "
            f"{_cell(r['ci_hi'], '.3f')}]")


def _html_table(title: str, headers: list[str], rows: list[tuple]) -> str:
    import html

    out = [f"<h3>{title}</h3><table><tr>" + "".join(f"<th>{h}</th>" for h in headers)
           + "</tr>"]
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(x)}</td>" for x in row) + "</tr>")
    out.append("</table>")
    return "".join(out)


def gravel_table_html(study: Path) -> str:
    """The campaign's gravel runs only (robustness/by_road.csv), default and slow brakes:
    issue 16's goals are stated on them. '' when the study has no by_road.csv."""
    src = Path(study) / "robustness" / "by_road.csv"
    if not src.is_file():
        return ""
    rows = [(r["class"], r["variant"], r["activated"], r["synchronized"], _rate_cell(r),
             _cell(r["median_t_sync_s"], ".2f"), _cell(r["median_v_loss_mps"], ".3f"),
             r["failures"])
            for r in _rows(src) if r["road"] == "gravel" and r["class"] in ("default", "slow")]
    return _html_table(
        "Gravel runs (issue 16's goals: &ge; 99 % of activated runs with the default brakes, "
        "&ge; 95 % with the slow ones)",
        ["brakes", "variant", "activated", "synchronized", "success [95 % CI]",
         "median t_sync (s)", "median v_loss (m/s)", "failures"], rows)


def goals_table_html(study: Path) -> str:
    """The goal check (robustness/goals.csv): the campaign's best variant beyond the thesis
    and best thesis variant on further gravel samples, against issue 16's goal rates. ''
    when the study has no goals.csv or it has no rows."""
    src = Path(study) / "robustness" / "goals.csv"
    rows = _rows(src) if src.is_file() else []
    if not rows:
        return ""

    def meets(r: dict) -> str:
        return ("yes (CI)" if r["meets_with_ci"] == "true"
                else "yes" if r["meets"] == "true" else "no")

    return _html_table(
        "Goal check (gravel only; `yes (CI)`: the Wilson lower bound reaches the goal)",
        ["brakes", "variant", "role", "activated", "synchronized", "success [95 % CI]", "goal",
         "meets", "median t_sync (s)", "median v_loss (m/s)", "failures"],
        [(r["class"], r["variant"], r["role"], r["activated"], r["synchronized"], _rate_cell(r),
          _cell(r["goal_rate"], ".2f"), meets(r), _cell(r["median_t_sync_s"], ".2f"),
          _cell(r["median_v_loss_mps"], ".3f"), r["failures"]) for r in rows])


def robustness_figures(study: Path, out_dir: Path) -> list[Path]:
    """Both figures of `study`/robustness into `out_dir`; [] when the study has none."""
    study, out_dir = Path(study), Path(out_dir)
    base = study / "robustness"
    written = []
    if (base / "summary.csv").is_file():
        written.append(campaign_figure(base / "summary.csv", out_dir / "robustness_campaign.png"))
    if (base / "authority.csv").is_file():
        written.append(authority_figure(base / "authority.csv", out_dir / "authority_map.png"))
    return written


def figures() -> list:
    """The report's figures of this family: (Figure, draw(study, out) -> notes)."""
    def _campaign(study: Path, out: Path) -> list[str]:
        src = Path(study) / "robustness" / "summary.csv"
        if not src.is_file():
            raise C.MissingData(f"{src} not found (the study ran without the campaign)")
        campaign_figure(src, out)
        return []

    def _authority(study: Path, out: Path) -> list[str]:
        src = Path(study) / "robustness" / "authority.csv"
        if not src.is_file():
            raise C.MissingData(f"{src} not found (the study ran without the authority map)")
        authority_figure(src, out)
        return []

    return [(C.Figure("robustness_campaign", "Robustness campaign",
                      "Success rate among activated runs with its 95 % Wilson interval, per "
                      "controller variant and brake class (default, slow 30 ms + 60 ms, random "
                      "0-50 ms dead time and 10-150 ms lag)."), _campaign),
            (C.Figure("authority_map", "Actuator authority map",
                      "Share of activated runs synchronized within the time limit per brake dead "
                      "time, lag and rate limit, for the campaign's best variant."), _authority)]
