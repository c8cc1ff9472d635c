"""TEST FIXTURE: writes a small synthetic study directory for the report tests.

The numbers are made up (closed-form functions of the tuning index with a fixed seed); they
only exercise the report's reading, plotting and verdict logic. Nothing in the product
reads this module.
"""

from __future__ import annotations

import csv
import json
import math
import random
from pathlib import Path

METRICS = ["synchronized", "failure", "t_start_s", "t_end_s", "t_sync_s", "v_loss_mps",
           "jerk_rms_mps3", "brake_impulse_Nms", "engine_impulse_Nms", "lock_times_s.ia",
           "lock_times_s.iw_front", "lock_times_s.iw_rear", "shock_energy_J",
           "peak_yaw_moment_Nm", "peak_brake_torque_Nm", "peak_brake_request_Nm"]


def _row(i, label, controller, params, t_sync, v_loss, brake, engine, ok=True, peak=1e4):
    row = {"run": i, "label": label, "scenario": label.split("/")[0], "controller": controller}
    row.update(params)
    if ok:
        row.update({"synchronized": "true", "failure": "", "t_start_s": 2.0, "t_end_s": 2.0 + t_sync,
                    "t_sync_s": t_sync, "v_loss_mps": v_loss, "jerk_rms_mps3": 0.5 + 0.1 * t_sync,
                    "brake_impulse_Nms": brake, "engine_impulse_Nms": engine,
                    "lock_times_s.ia": 2.0 + 0.4 * t_sync, "lock_times_s.iw_front": 2.0 + t_sync,
                    "lock_times_s.iw_rear": 2.0 + 0.9 * t_sync, "shock_energy_J": 3.0,
                    "peak_yaw_moment_Nm": 1e3, "peak_brake_torque_Nm": 0.9 * peak,
                    "peak_brake_request_Nm": peak})
    else:
        row.update({k: "" for k in METRICS})
        row.update({"synchronized": "false", "failure": "timeout: no lock within 15 s", "t_start_s": 2.0})
    return row


def _write_runs(path: Path, rows: list[dict]):
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(rows[0].keys())
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow(r)


def _trace(path: Path, road: str, seed: int):
    rng = random.Random(seed)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = (["t", "x", "v"] + [f"omega_{i}" for i in range(1, 5)] + [f"F_{i}" for i in range(1, 5)]
            + ["T_e"] + [f"T_b{i}" for i in range(1, 5)] + [f"mu_{i}" for i in range(1, 5)]
            + [f"est_F_{i}" for i in range(1, 5)] + ["req_T_e"] + [f"req_T_b{i}" for i in range(1, 5)]
            + ["driver_T_e", "req_engine_override"])
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        v = 11.0 if road == "split_mu" else 4.2
        for k in range(400):
            t = 0.02 * k
            x = v * t
            spin = 6.0 * math.exp(-max(0.0, t - 2.0)) if t > 2.0 else 0.0
            w_base = v / 0.5 * 1.1
            om = [w_base + spin, w_base, w_base + 0.5 * spin, w_base]
            forces = [2000 + 100 * math.sin(t), 9000, 2100, 9100]
            est = [fv + rng.gauss(0, 50) for fv in forces]
            mu = [0.1, 0.8, 0.1, 0.8] if road == "split_mu" else [max(0, rng.gauss(0.2, 0.1)) for _ in range(4)]
            tb = [3000 * spin / 6, 0, 1500 * spin / 6, 0]
            w.writerow([t, x, v - 0.01 * t] + om + forces + [8000] + tb + mu + est + [8000 - 500 * spin / 6] + tb
                      + [8000, 1 if t >= 2.0 else 0])


def write_synthetic_study(root: Path, mpc_fastest: bool = True) -> Path:
    root = Path(root)
    rng = random.Random(1)
    speed = {"lqr": 1.0, "mpc": 0.6 if mpc_fastest else 1.4, "smc": 1.2}
    loss = {"lqr": 0.2, "mpc": 0.8, "smc": 0.25}
    for road in ("split_mu", "gravel"):
        for c in ("lqr", "mpc", "smc"):
            rows = []
            for i in range(125):
                params = {f"{c}.q1": 10 ** (4 + i // 25), f"{c}.q2": 10 ** (4 + (i // 5) % 5),
                          f"{c}.q3": 10 ** (4 + i % 5)}
                slow = speed[c] * (3.0 if (road == "gravel" and c == "lqr") else 1.0)
                t_sync = slow * (1.5 + rng.random())
                rows.append(_row(i, f"{road}/{c}/{i:03d}", c, params, t_sync,
                                 loss[c] * t_sync * (0.8 + 0.4 * rng.random()),
                                 4000 * t_sync, 9000 * t_sync, ok=(i % 17 != 5),
                                 peak=(3e4 if c == "mpc" else 1e4) * (0.9 + 0.2 * rng.random())))
            _write_runs(root / "sweeps" / road / c / "runs.csv", rows)
        for m in ("zero", "driver_hold", "free", "limit_only"):
            rows = []
            for i in range(125):
                params = {"smc.k1": 5 + 11.25 * (i // 25), "smc.k2": 5 + 11.25 * ((i // 5) % 5),
                          "smc.k3": 5 + 11.25 * (i % 5), "control.engine_mode": m}
                r = random.Random(1000 + i)  # same tuning -> same base numbers in every mode
                t_sync = 2.0 + r.random()
                v_loss = (1.5 if (m == "zero" and road == "split_mu") else 0.3) * t_sync
                brake = (9000 if (m == "driver_hold" and road == "gravel") else 4000) * t_sync
                engine = 0.0 if m == "zero" else 8000 * t_sync
                rows.append(_row(i, f"{road}/smc_{m}/{i:03d}", "smc", params, t_sync, v_loss, brake, engine))
            _write_runs(root / "engine_modes" / road / m / "runs.csv", rows)
        for c in ("lqr", "mpc", "smc"):
            d = root / "representative" / road / c
            _trace(d / "trace.csv", road, 7)
            (d / "metrics.json").write_text(json.dumps(
                {"synchronized": True, "failure": None, "t_start_s": 2.0, "t_end_s": 5.0, "t_sync_s": 3.0,
                 "lock_times_s": {"ia": 3.0, "iw_front": 4.5, "iw_rear": 5.0}}))
            (d / "config.toml").write_text("[truck]\nr_m = 0.5\n[clutch]\nomega_lb_radps = 0.2\nomega_ub_radps = 1.5\n")
        rows = []
        i = 0
        for lag in [0.01 * (j + 1) for j in range(10)]:
            for dead in [0.01 * j for j in range(6)]:
                ok = not (road == "gravel" and lag + dead > 0.09)
                rows.append(_row(i, f"{road}/brake/{i:03d}", "smc",
                                 {"truck.brake_lag_s": lag, "truck.brake_dead_time_s": dead},
                                 2.0 + 10 * (lag + dead), 0.3, 5000, 8000, ok=ok))
                i += 1
        _write_runs(root / "brake_actuator" / road / "runs.csv", rows)
    # The robustness campaign and the authority map (study/robustness.hpp's columns).
    rob = []
    for cls in ("default", "slow", "random"):
        for j, (variant, ctrl) in enumerate((("lqr", "lqr"), ("smc", "smc"), ("smc+driver", "smc"))):
            act = 18 + j
            syn = act - 2 - j
            rob.append({"class": cls, "variant": variant, "controller": ctrl, "runs": 40,
                        "activated": act, "synchronized": syn, "released": j,
                        "success_rate": syn / act, "ci_lo": syn / act - 0.2,
                        "ci_hi": min(1.0, syn / act + 0.1), "resolved_rate": 1.0,
                        "within_limit_rate": 0.3, "median_t_sync_s": 2.0 + j,
                        "median_v_loss_mps": 0.1 * j, "failures": "aborted:timeout 2"})
    _write_runs(root / "robustness" / "summary.csv", rob)
    by_road = []
    for r in rob:
        for road, share in (("gravel", 2), ("split-mu", 1), ("patch", 0)):
            act = r["activated"] * share // 3
            syn = min(act, r["synchronized"] * share // 3)
            by_road.append({**{k: r[k] for k in ("class", "variant", "controller")},
                            "road": road, "runs": r["runs"] * share // 3, "activated": act,
                            "synchronized": syn, "released": 0,
                            "success_rate": syn / act if act else "",
                            "ci_lo": 0.5, "ci_hi": 1.0, "within_limit_rate": 0.3,
                            "median_t_sync_s": 2.0, "median_v_loss_mps": 0.1,
                            "failures": "aborted:timeout 1"})
    _write_runs(root / "robustness" / "by_road.csv", by_road)
    cells = []
    for dead in (0.0, 0.02, 0.05):
        for lag in (0.01, 0.06, 0.15):
            for rate in (20000, 200000):
                rate_ok = 0.9 - 4 * dead - lag
                cells.append({"dead_time_s": dead, "lag_s": lag, "rate_limit_Nm_per_s": rate,
                              "runs": 30, "activated": 20, "within_limit": round(20 * rate_ok),
                              "rate": rate_ok, "ci_lo": rate_ok - 0.2, "ci_hi": rate_ok + 0.1,
                              "meets": "false", "meets_with_ci": "false"})
    _write_runs(root / "robustness" / "authority.csv", cells)
    est = root / "estimator"
    _trace(est / "trace.csv", "split_mu", 3)
    (est / "metrics.json").write_text(json.dumps({"t_start_s": 2.0, "lock_times_s": {"ia": 3.0, "iw_front": 4.5}}))
    k = [10 ** (-2 + 0.05 * j) for j in range(81)]
    (root / "coupling.json").write_text(json.dumps({
        "k": k, "open_ratio": [-x / (3 * x + 16) for x in k],
        "locked_beta_ratio": [-(x + 2) / (x + 6) for x in k],
        "locked_delta_ratio": [2 / (x + 6) for x in k]}))
    (root / "study.json").write_text(json.dumps({
        "difflock_version": "test-fixture", "jobs": 2, "runs": 1876, "simulation_wall_s": 1.5,
        "runs_per_s": 1250.0,
        "brake_actuator": {"lag_key": "truck.brake_lag_s", "dead_time_key": "truck.brake_dead_time_s"}}))
    return root
