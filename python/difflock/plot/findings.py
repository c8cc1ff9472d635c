"""The findings table: the thesis's claims against this study's numbers, for each set of
runs (the reproduction grids and the study grids). The rules themselves, with their
statistics and the thesis sentences they test, are in findings_rules.py.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from . import _common as C
from . import findings_rules as FND
from .traces import _representative


@dataclass
class Finding:
    claim: str
    source: str
    rule: str
    measured: str = ""
    verdict: str = "no data"   # "holds" | "does not hold" | "no data"
    note: str = ""
    quote: str = ""            # the thesis sentence the rule tests (findings_rules.QUOTES)
    variant: str = ""          # which runs: a reproduction grid or the study grids


# Where each set of runs lives: the reproduction profile with either grid (issue 14), and
# the study with every extension on (the top-level sweeps/ and engine_modes/).
VARIANTS = (("reproduction/printed", "reproduction, printed grids (a)"),
            ("reproduction/bandwidth", "reproduction, bandwidth grids (b)"),
            ("", "study grids, extensions on"))


def _root(study: Path, root: str) -> Path:
    return study / root if root else study


def _sweeps(study: Path, road: str, root: str = "") -> dict[str, list[dict]]:
    out = {}
    for c in C.CONTROLLERS:
        try:
            out[c] = C.load_runs(_root(study, root) / "sweeps" / road / c / "runs.csv")
        except C.MissingData:
            pass
    return out


def _modes(study: Path, road: str, root: str = "") -> dict[str, list[dict]]:
    out = {}
    for m in C.ENGINE_MODES:
        try:
            out[m] = C.load_runs(_root(study, root) / "engine_modes" / road / m / "runs.csv")
        except C.MissingData:
            pass
    return out


def _engine_excess(study: Path) -> dict[str, float]:
    """Max over the synchronization window of (engine request - the driver's request the
    sample before activation) in the representative SMC traces (free mode)."""
    out = {}
    for road in C.ROADS:
        try:
            trace, metrics, _ = _representative(study, road, "smc")
        except C.MissingData:
            continue
        req, drv, ovr, t = (trace.get("req_T_e"), trace.get("driver_T_e"),
                            trace.get("req_engine_override"), trace.get("t"))
        t0 = metrics.get("t_start_s")
        if None in (req, drv, ovr, t) or not isinstance(t0, (int, float)):
            continue
        t1 = metrics.get("t_end_s") if isinstance(metrics.get("t_end_s"), (int, float)) else max(t)
        before = [d for ti, d in zip(t, drv) if ti < t0]
        held = before[-1] if before else drv[0]
        excess = [q - held for ti, q, o in zip(t, req, ovr) if t0 <= ti <= t1 and o > 0.5]
        if excess:
            out[C.ROAD_TITLES[road]] = max(excess)
    return out


def _finding(key: str, claim: str, variant: str, fn) -> Finding:
    src, quote = FND.QUOTES[key]
    f = Finding(claim, src, FND.RULE_TEXT[key], quote=quote, variant=variant)
    try:
        v = fn()
    except (FND.NoData, C.MissingData) as e:
        f.note = str(e)
        return f
    except ImportError:
        f.note = "scipy is not available"
        return f
    f.measured = "; ".join([e.text() for e in v.effects] + v.notes)
    f.verdict = "holds" if v.holds else "does not hold"
    return f


CLAIMS = {
    "mpc_fastest_split": "MPC synchronizes fastest on split-friction but loses the most speed",
    "lqr_worse_gravel": "LQR is noticeably slower than MPC and SMC on gravel",
    "no_tradeoff": "No significant trade-off between synchronization time and the other metrics",
    "zero_more_loss_split": "Zero engine torque loses more speed than driver-hold on split-friction",
    "driver_hold_brake_gravel": "On gravel the driver-hold mode costs more brake impulse than free",
    "limit_only_well": "Limiting the engine at the driver's pre-synchronization request would perform well",
    "mpc_low_effort_split": "On split-friction the MPC has the lowest brake impulse and the lowest RMS jerk",
    "smc_slowest_split": "On split-friction the SMC is the slowest and the LQR second",
    "mpc_peak_brake_gravel": "On gravel the best MPC tunings request roughly three times the peak brake torque "
                             "of the best SMC tunings",
}


def findings_for(study: Path, root: str = "", variant: str = "") -> list[Finding]:
    """The nine findings over one set of runs (root "" = the study grids)."""
    sw = lambda road: _sweeps(study, road, root)
    md = lambda road: _modes(study, road, root)
    rules = {
        "mpc_fastest_split": lambda: FND.rule_mpc_fastest_most_loss(sw("split_mu")),
        "lqr_worse_gravel": lambda: FND.rule_lqr_worse_gravel(sw("gravel")),
        "no_tradeoff": lambda: FND.rule_no_tradeoff({r: sw(r) for r in C.ROADS}),
        "zero_more_loss_split": lambda: FND.rule_zero_more_loss(md("split_mu")),
        "driver_hold_brake_gravel": lambda: FND.rule_driver_hold_more_brake(md("gravel")),
        "limit_only_well": lambda: FND.rule_limit_only_performs_well({r: md(r) for r in C.ROADS},
                                                                     _engine_excess(study)),
        "mpc_low_effort_split": lambda: FND.rule_mpc_low_effort(sw("split_mu")),
        "smc_slowest_split": lambda: FND.rule_smc_slowest(sw("split_mu")),
        "mpc_peak_brake_gravel": lambda: FND.rule_mpc_peak_brake(sw("gravel")),
    }
    return [_finding(k, CLAIMS[k], variant, fn) for k, fn in rules.items()]


def compute_findings(study: Path) -> list[Finding]:
    """Every finding for every variant present (the study grids always, the reproduction
    variants when the study wrote them)."""
    out = []
    for root, title in VARIANTS:
        if root and not (study / root).is_dir():
            continue
        out += findings_for(study, root, title)
    return out
