"""Fig. 5.1: estimated against true tire forces in transformed coordinates, with the
estimator's RMS error over the synchronization window.
"""

from __future__ import annotations

import math
from pathlib import Path

from . import _common as C
from .traces import _col, _events, _find_col


def _transformed(f1, f2, f3, f4):
    return ([(a + b + c + d) / 4 for a, b, c, d in zip(f1, f2, f3, f4)],
            [(a + b) / 2 - (c + d) / 2 for a, b, c, d in zip(f1, f2, f3, f4)],
            [a - b for a, b in zip(f1, f2)],
            [c - d for c, d in zip(f3, f4)])


def _sync_window(metrics: dict, t: list[float]) -> tuple[float, float]:
    """[activation, last lock] from metrics.json; the trace's ends where one is absent."""
    t0 = metrics.get("t_start_s")
    t0 = t0 if isinstance(t0, (int, float)) else min(t)
    t1 = metrics.get("t_end_s")
    if not isinstance(t1, (int, float)):
        locks = [x for x in (metrics.get("lock_times_s") or {}).values() if isinstance(x, (int, float))]
        t1 = max(locks) if locks else max(t)
    return t0, t1


def fig_estimator(study: Path, out: Path) -> list[str]:
    """Fig. 5.1: estimated vs true tire forces in transformed coordinates."""
    trace = C.load_trace(study / "estimator" / "trace.csv")
    try:
        metrics = C.load_json(study / "estimator" / "metrics.json")
    except C.MissingData:
        metrics = {}
    t = trace.get("t")
    true = [trace.get(f"F_{i}") for i in range(1, 5)]
    if t is None or any(c is None for c in true):
        raise C.MissingData("estimator trace lacks t or F_1..F_4")
    names = ("avg", "ia", "iw_front", "iw_rear")
    est_wheel = [_col(trace, f"est_F_{i}", f"est_F{i}") for i in range(1, 5)]
    if all(c is not None for c in est_wheel):
        est = _transformed(*est_wheel)
    else:
        est = [_col(trace, f"est_F_{n}", f"est_F_tilde_{n}", f"est_Ft_{n}", f"est_force_{n}",
                    f"est_force_{n}_N", f"est_F_{n}_N") for n in names]
        for i, n in enumerate(names):
            if est[i] is None:
                est[i] = (_find_col(trace, "est_", ("force", n), ("iw",) if n == "ia" else ())
                          or _find_col(trace, "est_F", (n,), ("iw",) if n == "ia" else ()))
        if all(c is None for c in est):
            raise C.MissingData("estimator trace has no estimated tire-force columns (est_F_* / est_force_*)")
        # The IA force is not estimated while the IA is locked (the state is dropped).
        lock_ia = trace.get("lock_ia")
        if est[1] is not None and lock_ia is not None:
            est[1] = [math.nan if li > 0.5 else e for e, li in zip(est[1], lock_ia)]
    tr = _transformed(*true)
    plt = C.plt()
    fig, ax = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    titles = (r"$F^{avg}_{1234}$", r"$F^\Delta_{12-34}$", r"$F^\Delta_{12}$", r"$F^\Delta_{34}$")
    notes = []
    t0, t1 = _sync_window(metrics, t)
    for a, ttl, tv, ev in zip(ax, titles, tr, est):
        a.plot(t, tv, color="k", label="true")
        if ev is not None:
            a.plot(t, ev, color="tab:orange", ls="--", label="estimated")
            # Over the synchronization window only (thesis §4.3: every metric is evaluated
            # from activation to the last lock): after the locks engage, the lock, not the
            # tire, carries the difference, so post-lock samples do not measure the estimator.
            err = [e - x for ti, e, x in zip(t, ev, tv)
                   if t0 <= ti <= t1 and math.isfinite(e) and math.isfinite(x)]
            if err:
                rms = math.sqrt(sum(e * e for e in err) / len(err))
                notes.append(f"{ttl}: RMS error {rms:.4g} N over {len(err)} samples "
                             f"(synchronization window {t0:.3g}-{t1:.3g} s)")
        a.set_ylabel(ttl + " [N]")
        a.grid(True, alpha=0.3)
        for e in _events(metrics):
            a.axvline(e, color="grey", ls="--", lw=0.8)
    ax[0].legend()
    ax[-1].set_xlabel("t [s]")
    C.save(fig, out)
    return notes


def figures() -> list:
    """The report's figures of this family: (Figure, draw(study, out) -> notes)."""
    return [(C.Figure("fig5_1_estimator", "Fig. 5.1: tire-force estimator",
                      "Estimated and true tire forces in transformed coordinates on the split-friction "
                      "road; dashed lines: start, IA lock, last IW lock."),
             fig_estimator)]
