"""The thesis's findings as testable rules (issue 14 B), used by the study report (difflock.plot.findings).

Each rule quotes the thesis sentence it tests and makes the comparison the thesis makes:
controllers against each other over their tuning sweeps (unpaired: each controller has its
own grid), engine modes of the SMC against each other tuning by tuning (paired: the same
125 tunings run in every mode). Every rule reports an effect size with a 95 % confidence
interval and a p-value, and its verdict is computed from them by the rule printed beside
it; nothing is adjusted afterwards.

Statistics (scipy.stats):
  unpaired   ratio of medians B/A of the synchronized runs, CI by a percentile bootstrap
             (numpy, fixed seed, so the report is reproducible), one-sided Mann-Whitney U test
  paired     median of the per-tuning ratios B/A over the tunings where both runs
             synchronized, CI by the bootstrap, one-sided Wilcoxon signed-rank test on the
             differences
  trend      Spearman's rho with a Fisher-z CI
A directional claim "B is larger than A" holds when p < ALPHA and the CI's lower bound
exceeds 1 (the two agree except in edge cases; both are required).

Rules take plain groups of run rows (dicts as difflock.plot.load_runs returns them), so
unit tests can hand them synthetic data whose verdict is known.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass

ALPHA = 0.05
BOOTSTRAP = 2000
SEED = 14


class NoData(Exception):
    """A rule cannot be evaluated: the runs it compares are absent or too few."""


@dataclass
class Effect:
    """One comparison: ratio (B/A), its 95 % CI, the p-value of the one-sided test."""
    what: str
    ratio: float
    lo: float
    hi: float
    p: float
    n: str  # sample sizes, e.g. "125 vs 98" or "97 pairs"

    def text(self) -> str:
        return f"{self.what}: {self.ratio:.3g} [{self.lo:.3g}, {self.hi:.3g}], p = {self.p:.2g} ({self.n})"

    def greater(self) -> bool:
        """B significantly larger than A."""
        return self.p < ALPHA and self.lo > 1.0


@dataclass
class Verdict:
    holds: bool
    effects: list[Effect]
    notes: list[str]


def _ok(rows: list[dict]) -> list[dict]:
    return [r for r in rows if r.get("synchronized") is True]


def _vals(rows: list[dict], key: str) -> list[float]:
    return [r[key] for r in _ok(rows) if isinstance(r.get(key), (int, float)) and math.isfinite(r[key])]


def _resampled_medians(x: list[float], rng) -> "numpy.ndarray":
    import numpy as np
    a = np.asarray(x, dtype=float)
    return np.median(a[rng.integers(0, len(a), size=(BOOTSTRAP, len(a)))], axis=1)


def _interval(samples) -> tuple[float, float]:
    """Percentile 95 % interval of bootstrap replicates."""
    import numpy as np
    with np.errstate(divide="ignore", invalid="ignore"):
        lo, hi = np.percentile(samples, [2.5, 97.5])
    return float(lo), float(hi)


def _boot_ratio_of_medians(a: list[float], b: list[float]) -> tuple[float, float]:
    import numpy as np
    rng = np.random.default_rng(SEED)
    ma, mb = _resampled_medians(a, rng), _resampled_medians(b, rng)
    with np.errstate(divide="ignore", invalid="ignore"):
        return _interval(mb / ma)


def _boot_median(x: list[float]) -> tuple[float, float]:
    import numpy as np
    return _interval(_resampled_medians(x, np.random.default_rng(SEED)))


def _ratio(b: float, a: float) -> float:
    if a == 0.0:
        return math.inf if b > 0 else (1.0 if b == 0 else -math.inf)
    return b / a


def unpaired(what: str, a: list[float], b: list[float], min_n: int = 5) -> Effect:
    """B/A ratio of medians; one-sided test that B > A (Mann-Whitney U)."""
    from scipy.stats import mannwhitneyu
    if len(a) < min_n or len(b) < min_n:
        raise NoData(f"{what}: fewer than {min_n} synchronized runs ({len(a)} vs {len(b)})")
    ratio = _ratio(statistics.median(b), statistics.median(a))
    lo, hi = _boot_ratio_of_medians(a, b)
    p = float(mannwhitneyu(b, a, alternative="greater").pvalue)
    return Effect(what, ratio, lo, hi, p, f"{len(b)} vs {len(a)} runs")


def paired(what: str, a_rows: list[dict], b_rows: list[dict], key: str, min_n: int = 5) -> Effect:
    """Per-tuning B/A: median ratio; one-sided Wilcoxon signed-rank test that B > A.
    Rows are matched by position (run index = tuning index in every mode)."""
    from scipy.stats import wilcoxon
    if len(a_rows) != len(b_rows):
        raise NoData(f"{what}: {len(a_rows)} and {len(b_rows)} runs cannot be paired")
    pairs = []
    for ra, rb in zip(a_rows, b_rows):
        if ra.get("synchronized") is True and rb.get("synchronized") is True:
            x, y = ra.get(key), rb.get(key)
            if isinstance(x, (int, float)) and isinstance(y, (int, float)) and math.isfinite(x) and math.isfinite(y):
                pairs.append((x, y))
    if len(pairs) < min_n:
        raise NoData(f"{what}: fewer than {min_n} tunings synchronized in both ({len(pairs)})")
    diffs = [y - x for x, y in pairs]
    ratios = [_ratio(y, x) for x, y in pairs]
    ratios_f = [r for r in ratios if math.isfinite(r)]
    if not ratios_f:
        raise NoData(f"{what}: no finite per-tuning ratio")
    lo, hi = _boot_median(ratios_f)
    if all(d == 0 for d in diffs):
        p = 1.0
    else:
        p = float(wilcoxon(diffs, alternative="greater", zero_method="wilcox").pvalue)
    return Effect(what, statistics.median(ratios_f), lo, hi, p, f"{len(pairs)} pairs")


def spearman(x: list[float], y: list[float]) -> tuple[float, float, float, float]:
    """rho, p (two-sided), Fisher-z 95 % CI."""
    from scipy.stats import spearmanr
    n = len(x)
    if n < 8:
        raise NoData("fewer than 8 synchronized runs")
    if len(set(x)) < 2 or len(set(y)) < 2:
        raise NoData("constant metric: no correlation defined")
    res = spearmanr(x, y)
    rho, p = float(res[0]), float(res[1])
    if math.isnan(rho):
        raise NoData("undefined correlation")
    z = math.atanh(max(min(rho, 0.999999), -0.999999))
    half = 1.959964 / math.sqrt(n - 3)
    return rho, p, math.tanh(z - half), math.tanh(z + half)


# ----------------------------------------------------------------------------- rules
# Each rule: (groups) -> Verdict. `sweeps` maps controller -> rows of one road; `modes`
# maps engine mode -> rows of one road (same tuning order in every mode).

def _need(groups: dict, names) -> None:
    missing = [n for n in names if n not in groups]
    if missing:
        raise NoData("missing runs for " + ", ".join(missing))


def rule_mpc_fastest_most_loss(sweeps: dict) -> Verdict:
    """§5.5.1 split-friction: MPC t_sync below LQR's and SMC's, MPC v_loss above both."""
    _need(sweeps, ("lqr", "mpc", "smc"))
    eff = []
    for other in ("lqr", "smc"):
        eff.append(unpaired(f"t_sync {other.upper()}/MPC", _vals(sweeps["mpc"], "t_sync_s"),
                            _vals(sweeps[other], "t_sync_s")))
    for other in ("lqr", "smc"):
        eff.append(unpaired(f"v_loss MPC/{other.upper()}", _vals(sweeps[other], "v_loss_mps"),
                            _vals(sweeps["mpc"], "v_loss_mps")))
    return Verdict(all(e.greater() for e in eff), eff, [])


def rule_lqr_worse_gravel(sweeps: dict) -> Verdict:
    """§5.6.1 gravel: LQR t_sync above both MPC's and SMC's."""
    _need(sweeps, ("lqr", "mpc", "smc"))
    eff = [unpaired(f"t_sync LQR/{o.upper()}", _vals(sweeps[o], "t_sync_s"), _vals(sweeps["lqr"], "t_sync_s"))
           for o in ("mpc", "smc")]
    notes = ["synchronized: " + ", ".join(f"{c.upper()} {len(_ok(sweeps[c]))}/{len(sweeps[c])}" for c in ("lqr", "mpc", "smc"))]
    return Verdict(all(e.greater() for e in eff), eff, notes)


TRADEOFF_RHO = -0.3
TRADEOFF_METRICS = ("v_loss_mps", "jerk_rms_mps3", "brake_impulse_Nms", "engine_impulse_Nms")


def rule_no_tradeoff(sweeps_by_road: dict) -> Verdict:
    """ch. 6: no metric gets significantly worse as t_sync falls. A trade-off is a Spearman
    rho between t_sync and the metric whose whole 95 % CI lies below TRADEOFF_RHO."""
    eff, notes, tested = [], [], 0
    trade = False
    for road, sweeps in sweeps_by_road.items():
        for c, rows in sweeps.items():
            ok = _ok(rows)
            for m in TRADEOFF_METRICS:
                pairs = [(r["t_sync_s"], r[m]) for r in ok
                         if isinstance(r.get("t_sync_s"), (int, float)) and isinstance(r.get(m), (int, float))]
                try:
                    rho, p, lo, hi = spearman([a for a, _ in pairs], [b for _, b in pairs])
                except NoData:
                    continue
                tested += 1
                if hi < TRADEOFF_RHO:
                    trade = True
                    notes.append(f"trade-off {c.upper()}/{road}/{m}: rho {rho:.2f} [{lo:.2f}, {hi:.2f}], p {p:.2g}")
                eff.append(Effect(f"rho {c.upper()}/{road}/{m}", rho, lo, hi, p, f"{len(pairs)} runs"))
    if tested == 0:
        raise NoData("no sweep with enough synchronized runs")
    worst = min(eff, key=lambda e: e.ratio)
    return Verdict(not trade, [worst], [f"{tested} correlations tested; most negative shown"] + notes)


def rule_zero_more_loss(modes: dict) -> Verdict:
    """§5.7.1 split-friction: zero vs driver-hold, paired by tuning: more v_loss with zero."""
    _need(modes, ("zero", "driver_hold"))
    e = paired("v_loss zero/driver-hold", modes["driver_hold"], modes["zero"], "v_loss_mps")
    return Verdict(e.greater(), [e], [])


def rule_driver_hold_more_brake(modes: dict) -> Verdict:
    """§5.7.1 gravel: driver-hold vs free (the controller's engine control), paired by
    tuning: more brake impulse with driver-hold."""
    _need(modes, ("driver_hold", "free"))
    e = paired("brake impulse driver-hold/free", modes["free"], modes["driver_hold"], "brake_impulse_Nms")
    return Verdict(e.greater(), [e], [])


LIMIT_MARGIN = 1.10  # "would perform well": not more than 10 % slower or lossier than free


def rule_limit_only_performs_well(modes_by_road: dict, engine_excess_Nm: dict) -> Verdict:
    """§5.7.1 / ch. 6: limiting at the driver's pre-synchronization request performs well.
    Holds when on every road limit-only synchronizes at least as many tunings as free and
    the upper CI bounds of the paired ratios limit-only/free of t_sync and v_loss are below
    LIMIT_MARGIN (v_loss compared as v_loss + 1 m/s so a ratio of small losses is defined);
    and the representative free-mode runs never request more than the pre-activation
    request (by more than 1 N m), the thesis's observation."""
    eff, notes, ok = [], [], True
    any_road = False
    for road, modes in modes_by_road.items():
        if "free" not in modes or "limit_only" not in modes:
            continue
        any_road = True
        free, lim = modes["free"], modes["limit_only"]
        nf, nl = len(_ok(free)), len(_ok(lim))
        notes.append(f"{road}: synchronized free {nf}/{len(free)}, limit-only {nl}/{len(lim)}")
        ok = ok and nl >= nf
        e = paired(f"{road} t_sync limit-only/free", free, lim, "t_sync_s")
        shifted = lambda rows: [dict(r, v_shift=r["v_loss_mps"] + 1.0) if isinstance(r.get("v_loss_mps"), (int, float)) else r for r in rows]
        ev = paired(f"{road} (v_loss+1) limit-only/free", shifted(free), shifted(lim), "v_shift")
        eff += [e, ev]
        ok = ok and e.hi < LIMIT_MARGIN and ev.hi < LIMIT_MARGIN
    if not any_road:
        raise NoData("no free and limit-only runs")
    for road, x in engine_excess_Nm.items():
        notes.append(f"{road} representative free run: max(request - pre-activation request) = {x:.4g} N m")
        ok = ok and x <= 1.0
    return Verdict(ok, eff, notes)


def rule_mpc_low_effort(sweeps: dict) -> Verdict:
    """§5.5.1 split-friction: MPC brake impulse and RMS jerk below LQR's and SMC's."""
    _need(sweeps, ("lqr", "mpc", "smc"))
    eff = []
    for m, name in (("brake_impulse_Nms", "brake impulse"), ("jerk_rms_mps3", "jerk")):
        for o in ("lqr", "smc"):
            eff.append(unpaired(f"{name} {o.upper()}/MPC", _vals(sweeps["mpc"], m), _vals(sweeps[o], m)))
    return Verdict(all(e.greater() for e in eff), eff, [])


def rule_smc_slowest(sweeps: dict) -> Verdict:
    """§5.5.1 split-friction: t_sync MPC < LQR < SMC."""
    _need(sweeps, ("lqr", "mpc", "smc"))
    eff = [unpaired("t_sync LQR/MPC", _vals(sweeps["mpc"], "t_sync_s"), _vals(sweeps["lqr"], "t_sync_s")),
           unpaired("t_sync SMC/LQR", _vals(sweeps["lqr"], "t_sync_s"), _vals(sweeps["smc"], "t_sync_s"))]
    return Verdict(all(e.greater() for e in eff), eff, [])


def pareto_2d(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the non-dominated points (both minimized)."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


PEAK_RANGE = (2.0, 4.0)  # "roughly three times"


def rule_mpc_peak_brake(sweeps: dict, key: str = "peak_brake_request_Nm") -> Verdict:
    """§5.6.1 gravel: peak brake torque REQUESTS of the best MPC tunings ~3x the best SMC
    tunings'. Best = the t_sync-v_loss front; ratio of the fronts' medians MPC/SMC with a
    bootstrap CI; holds when the ratio lies in PEAK_RANGE and its CI excludes 1."""
    _need(sweeps, ("mpc", "smc"))
    fronts = {}
    for c in ("mpc", "smc"):
        ok = [r for r in _ok(sweeps[c]) if all(isinstance(r.get(k), (int, float)) for k in ("t_sync_s", "v_loss_mps", key))]
        if not ok:
            raise NoData(f"no synchronized {c} run with {key}")
        fronts[c] = [ok[i][key] for i in pareto_2d([(r["t_sync_s"], r["v_loss_mps"]) for r in ok])]
    a, b = fronts["smc"], fronts["mpc"]
    ratio = _ratio(statistics.median(b), statistics.median(a))
    lo, hi = _boot_ratio_of_medians(a, b)
    e = Effect(f"front median {key} MPC/SMC", ratio, lo, hi, math.nan, f"{len(b)} vs {len(a)} front runs")
    holds = PEAK_RANGE[0] <= ratio <= PEAK_RANGE[1] and lo > 1.0
    return Verdict(holds, [e], [])


# The thesis sentence each rule tests, verbatim (shared/spec/thesis.md).
QUOTES = {
    "mpc_fastest_split": ("§5.5.1", "On the split-friction road, the MPC achieves the shortest synchronization "
                          "time but at the cost of the largest velocity loss"),
    "lqr_worse_gravel": ("§5.6.1", "On the gravel road, the LQR performs noticeably worse than both the MPC and "
                         "SMC in terms of synchronization time."),
    "no_tradeoff": ("ch. 6", "No significant trade-off was found between synchronization time and the other "
                    "performance metrics."),
    "zero_more_loss_split": ("§5.7.1", "The zero-torque and driver cases produce similar synchronization times, "
                             "but the zero-torque case results in significantly more velocity loss."),
    "driver_hold_brake_gravel": ("§5.7.1", "However, in the driver case, when engine torque is not reduced, the "
                                 "brake torque must increase substantially to counteract the resulting "
                                 "wheel-speed differences"),
    "limit_only_well": ("§5.7.1", "in neither scenario does the controller request more engine torque than the "
                        "driver's original request, suggesting that an implementation in which the controller "
                        "only limits, rather than actively increases, engine torque would perform well"),
    "mpc_low_effort_split": ("§5.5.1", "The MPC also has the lowest total brake energy and lowest RMS jerk"),
    "smc_slowest_split": ("§5.5.1", "The LQR is the second fastest, while the SMC is the slowest of the three."),
    "mpc_peak_brake_gravel": ("§5.6.1", "The best-performing MPC tunings rely on peak brake torque requests "
                              "roughly three times higher than the corresponding SMC tunings"),
}

RULE_TEXT = {
    "mpc_fastest_split": "split-friction sweeps: MPC's t_sync lower than LQR's and SMC's and its v_loss higher "
                         "than both (unpaired: ratio of medians, bootstrap CI, one-sided Mann-Whitney)",
    "lqr_worse_gravel": "gravel sweeps: LQR's t_sync higher than MPC's and SMC's (unpaired, as above)",
    "no_tradeoff": f"every sweep: no Spearman rho between t_sync and {', '.join(TRADEOFF_METRICS)} whose "
                   f"95 % CI lies wholly below {TRADEOFF_RHO}",
    "zero_more_loss_split": "split-friction SMC engine modes: v_loss zero vs driver-hold paired by tuning "
                            "(median ratio, bootstrap CI, one-sided Wilcoxon)",
    "driver_hold_brake_gravel": "gravel SMC engine modes: brake impulse driver-hold vs free paired by tuning",
    "limit_only_well": "both roads: limit-only (at the pre-activation request) synchronizes at least as many "
                       f"tunings as free, paired t_sync and v_loss ratios' CI upper bounds below {LIMIT_MARGIN}; "
                       "representative free runs never request more than the pre-activation request + 1 N m",
    "mpc_low_effort_split": "split-friction sweeps: MPC's brake impulse and RMS jerk lower than LQR's and SMC's",
    "smc_slowest_split": "split-friction sweeps: t_sync MPC < LQR < SMC",
    "mpc_peak_brake_gravel": "gravel sweeps: median peak brake REQUEST over the t_sync-v_loss front, MPC/SMC "
                             f"in [{PEAK_RANGE[0]}, {PEAK_RANGE[1]}] with its CI above 1",
}
