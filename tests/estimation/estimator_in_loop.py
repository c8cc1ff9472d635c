#!/usr/bin/env python3
"""The estimator options with the controllers in the loop (issue 16 item 2; measurement tool,
not registered with ctest).

For each controller, brake class and estimator variant: `difflock simulate` on the gravel
scenario for N seeds (left 1000 + 2i, right + 1, i = 0..N-1: the robustness campaign's
convention), nothing else changed; prints a Markdown table of synchronized/activated, the
median t_sync and v_loss of the synchronized runs, and the failures by reason.

    python3 tests/estimation/estimator_in_loop.py [--difflock build/difflock] [--seeds 30]
        [--controllers mpc_act,smc] [--brakes default,slow] [--tracking]

--tracking adds the estimate's RMS error and lag in the loop: the transformed force
differences F_ia, F_iw_front, F_iw_rear (est_F_* against T F of the true F_1..4) over every
synchronizing run's window from activation to the first lock engagement, pooled over the
seeds, with the definitions of src/difflock/estimation/force_tracking.hpp (lag: the delay
0..300 ms maximizing the pooled cross-correlation, refined by a parabola). Each variant
runs its own closed loop, so the windows differ between variants.
"""
import argparse
import json
import statistics
import subprocess
import tempfile
from pathlib import Path

import numpy as np

BRAKES = {
    "default": [],
    "slow": ["truck.brake_dead_time_s=0.03", "truck.brake_lag_s=0.06"],
}
VARIANTS = {
    "random_walk": [],
    "integrated_random_walk": ['estimator.force_model="integrated_random_walk"'],
    "random_walk + actuator_model": ['estimator.brake_input="actuator_model"'],
    "integrated_random_walk + actuator_model": [
        'estimator.force_model="integrated_random_walk"',
        'estimator.brake_input="actuator_model"',
    ],
}


def tracking(truth, est, dt=0.01, max_lag=0.3):
    """RMS error (N) and lag (ms) pooled over channels (force_tracking.hpp)."""
    n = sum(len(t) for t in truth)
    rms = np.sqrt(sum(((e - t) ** 2).sum() for t, e in zip(truth, est)) / n)
    shifts = int(round(max_lag / dt))
    cc = []
    for s in range(shifts + 2):
        acc = 0.0
        for t, e in zip(truth, est):
            tt, ee, m = t - t.mean(), e - e.mean(), len(t)
            acc += (ee[s:] * tt[: m - s]).sum() / (m - s)
        cc.append(acc)
    best = int(np.argmax(cc[: shifts + 1]))
    shift = float(best)
    if 0 < best:
        a, b, c = cc[best - 1], cc[best], cc[best + 1]
        if a - 2 * b + c < 0:
            shift += 0.5 * (a - c) / (a - 2 * b + c)
    return rms, 1e3 * shift * dt


def window_channels(trace):
    """Force differences from activation to the first lock, or None without a window."""
    d = np.genfromtxt(trace, delimiter=",", names=True, dtype=None, encoding=None)
    active = np.where(d["phase"] != "inactive")[0]
    if len(active) == 0:
        return None
    locks = np.where(d["lock_ia"] + d["lock_iw_front"] + d["lock_iw_rear"] > 0)[0]
    a, b = active[0], (locks[0] if len(locks) else len(d))
    if b - a < 2 * 31:
        return None
    F = [d[f"F_{k}"][a:b] for k in range(1, 5)]
    truth = [0.5 * (F[0] + F[1] - F[2] - F[3]), F[0] - F[1], F[2] - F[3]]
    est = [d["est_F_" + c][a:b] for c in ("ia", "iw_front", "iw_rear")]
    return truth, est


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--difflock", default="build/difflock")
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--controllers", default="mpc_act,smc")
    ap.add_argument("--brakes", default="default,slow")
    ap.add_argument("--tracking", action="store_true")
    a = ap.parse_args()
    extra = " in-loop RMS error N | in-loop lag ms |" if a.tracking else ""
    print("| controller | brakes | estimator | synchronized/activated | median t_sync s "
          "| median v_loss m/s | failures |" + extra)
    print("|---|---|---|---|---|---|---|" + ("---|---|" if a.tracking else ""))
    with tempfile.TemporaryDirectory() as tmp:
        out = str(Path(tmp) / "run")
        for c in a.controllers.split(","):
            for b in a.brakes.split(","):
                for name, sets in VARIANTS.items():
                    sync = act = 0
                    t_sync, v_loss, failures = [], [], {}
                    pooled = ([[], [], []], [[], [], []])
                    for i in range(a.seeds):
                        s = 1000 + 2 * i
                        cmd = [a.difflock, "simulate", "--scenario", "gravel", "--controller", c,
                               *([] if a.tracking else ["--no-trace"]), "--out", out, "--force",
                               "--set", f"road.gravel_seed_left={s}",
                               "--set", f"road.gravel_seed_right={s + 1}"]
                        for x in BRAKES[b] + sets:
                            cmd += ["--set", x]
                        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
                        m = json.loads((Path(out) / "metrics.json").read_text())
                        if m.get("t_start_s") is None:
                            continue
                        act += 1
                        if a.tracking:
                            w = window_channels(Path(out) / "trace.csv")
                            if w is not None:
                                for k in range(3):
                                    pooled[0][k].append(w[0][k])
                                    pooled[1][k].append(w[1][k])
                        if m.get("synchronized"):
                            sync += 1
                            t_sync.append(m["t_sync_s"])
                            v_loss.append(m["v_loss_mps"])
                        else:
                            f = m.get("failure", "?")
                            failures[f] = failures.get(f, 0) + 1
                    med = lambda x: f"{statistics.median(x):.2f}" if x else "-"
                    fails = ", ".join(f"{k} {v}" for k, v in sorted(failures.items()))
                    row = (f"| {c} | {b} | {name} | {sync}/{act} | {med(t_sync)} | "
                           f"{med(v_loss)} | {fails} |")
                    if a.tracking and pooled[0][0]:
                        rms, lag = tracking([np.concatenate(x) for x in pooled[0]],
                                            [np.concatenate(x) for x in pooled[1]])
                        row += f" {rms:.0f} | {lag:.1f} |"
                    print(row, flush=True)


if __name__ == "__main__":
    main()
