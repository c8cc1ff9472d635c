"""Each findings rule of python/difflock/plot/findings_rules.py on synthetic runs whose verdict is
known: one data set where the thesis's claim is true by construction (the rule must say
"holds") and one where it is false (the rule must say "does not hold"). A rule that cannot
fail is a defect, so every rule has both.

Run: /usr/bin/python3 -m unittest discover -s python/tests   (CTest: report_python)
"""

from __future__ import annotations

import math
import random
import sys
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from difflock.plot import findings_rules as F  # noqa: E402


def run(t_sync=1.0, v_loss=0.3, jerk=2.0, brake=4000.0, engine=8000.0, peak=5000.0, ok=True):
    if not ok:
        return {"synchronized": False}
    return {"synchronized": True, "t_sync_s": t_sync, "v_loss_mps": v_loss, "jerk_rms_mps3": jerk,
            "brake_impulse_Nms": brake, "engine_impulse_Nms": engine, "peak_brake_request_Nm": peak}


def sweep(seed: int, n: int = 125, **scale) -> list[dict]:
    """n runs whose metrics are `scale` times a common lognormal spread (10 %). All metrics
    rise with t_sync (faster is better everywhere: no trade-off)."""
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        f = math.exp(rng.gauss(0.0, 0.1))
        out.append(run(t_sync=scale.get("t", 1.0) * f, v_loss=scale.get("v", 0.3) * f,
                       jerk=scale.get("j", 2.0) * f, brake=scale.get("b", 4000.0) * f,
                       engine=scale.get("e", 8000.0) * f, peak=scale.get("p", 5000.0) * f))
    return out


def modes(seed: int, n: int = 125, **mode_scale) -> dict[str, list[dict]]:
    """The same n tunings in each mode (paired): tuning i has base metrics b_i, and mode m
    multiplies each metric by mode_scale[m] (dict of metric scales) and 1 % noise."""
    rng = random.Random(seed)
    base = [math.exp(rng.gauss(0.0, 0.3)) for _ in range(n)]
    out = {}
    for m in ("zero", "driver_hold", "free", "limit_only"):
        s = mode_scale.get(m, {})
        r2 = random.Random(seed + hash(m) % 1000)
        out[m] = [run(t_sync=s.get("t", 1.0) * b * (1 + 0.01 * r2.gauss(0, 1)),
                      v_loss=s.get("v", 0.3) * b * (1 + 0.01 * r2.gauss(0, 1)),
                      brake=s.get("b", 4000.0) * b * (1 + 0.01 * r2.gauss(0, 1)))
                  for b in base]
    return out


class Statistics(unittest.TestCase):
    def test_unpaired_detects_a_known_shift_and_not_its_absence(self):
        a = [x["t_sync_s"] for x in sweep(1)]
        b = [x["t_sync_s"] for x in sweep(2, t=1.5)]
        e = F.unpaired("b/a", a, b)
        self.assertAlmostEqual(e.ratio, 1.5, delta=0.1)
        self.assertLess(e.lo, 1.5)
        self.assertGreater(e.hi, 1.5)  # the CI covers the true ratio
        self.assertTrue(e.greater())
        same = F.unpaired("a/a'", a, [x["t_sync_s"] for x in sweep(3)])
        self.assertFalse(same.greater())

    def test_paired_uses_the_pairing(self):
        # Tuning spread 30 % but a 3 % effect: only pairing by tuning sees it.
        m = modes(5, driver_hold={"b": 4000.0 * 1.03})
        e = F.paired("dh/free", m["free"], m["driver_hold"], "brake_impulse_Nms")
        self.assertAlmostEqual(e.ratio, 1.03, delta=0.005)
        self.assertTrue(e.greater())
        a = [x["brake_impulse_Nms"] for x in m["free"]]
        b = [x["brake_impulse_Nms"] for x in m["driver_hold"]]
        self.assertFalse(F.unpaired("unpaired", a, b).greater())

    def test_too_few_runs_is_no_data(self):
        with self.assertRaises(F.NoData):
            F.unpaired("x", [1.0, 2.0], [1.0, 2.0, 3.0, 4.0, 5.0])
        with self.assertRaises(F.NoData):
            F.paired("x", [run()] * 3, [run()] * 4, "t_sync_s")


class Rules(unittest.TestCase):
    def test_mpc_fastest_most_loss(self):
        good = {"lqr": sweep(1, t=1.4), "mpc": sweep(2, t=0.8, v=0.6), "smc": sweep(3, t=1.6)}
        self.assertTrue(F.rule_mpc_fastest_most_loss(good).holds)
        bad = dict(good, mpc=sweep(2, t=0.8, v=0.2))  # fastest but loses the least
        self.assertFalse(F.rule_mpc_fastest_most_loss(bad).holds)

    def test_lqr_worse_gravel(self):
        good = {"lqr": sweep(1, t=3.0), "mpc": sweep(2, t=2.0), "smc": sweep(3, t=2.1)}
        self.assertTrue(F.rule_lqr_worse_gravel(good).holds)
        bad = dict(good, smc=sweep(3, t=3.5))  # SMC slower than LQR
        self.assertFalse(F.rule_lqr_worse_gravel(bad).holds)

    def test_no_tradeoff(self):
        good = {"split_mu": {"lqr": sweep(1), "mpc": sweep(2), "smc": sweep(3)}}
        self.assertTrue(F.rule_no_tradeoff(good).holds)
        rows = sweep(4)
        for r in rows:
            r["brake_impulse_Nms"] = 4000.0 / r["t_sync_s"]  # faster costs more brake
        bad = {"split_mu": {"lqr": sweep(1), "mpc": sweep(2), "smc": rows}}
        v = F.rule_no_tradeoff(bad)
        self.assertFalse(v.holds)
        self.assertTrue(any("SMC/split_mu/brake_impulse_Nms" in n for n in v.notes))

    def test_zero_more_loss(self):
        self.assertTrue(F.rule_zero_more_loss(modes(1, zero={"v": 0.9})).holds)
        self.assertFalse(F.rule_zero_more_loss(modes(1, zero={"v": 0.3})).holds)
        self.assertFalse(F.rule_zero_more_loss(modes(1, zero={"v": 0.2})).holds)

    def test_driver_hold_more_brake(self):
        self.assertTrue(F.rule_driver_hold_more_brake(modes(2, driver_hold={"b": 4800.0})).holds)
        self.assertFalse(F.rule_driver_hold_more_brake(modes(2, driver_hold={"b": 3000.0})).holds)

    def test_limit_only_performs_well(self):
        same = {"split_mu": modes(3), "gravel": modes(4)}
        self.assertTrue(F.rule_limit_only_performs_well(same, {"split": 0.0}).holds)
        # The controller requested more than the driver did before activation.
        self.assertFalse(F.rule_limit_only_performs_well(same, {"split": 500.0}).holds)
        # Limiting costs 30 % in t_sync on gravel.
        slow = {"split_mu": modes(3), "gravel": modes(4, limit_only={"t": 1.3})}
        self.assertFalse(F.rule_limit_only_performs_well(slow, {}).holds)
        # Limit-only synchronizes fewer tunings than free.
        m = modes(5)
        m["limit_only"] = [run(ok=False) if i % 10 == 0 else r for i, r in enumerate(m["limit_only"])]
        self.assertFalse(F.rule_limit_only_performs_well({"gravel": m}, {}).holds)

    def test_mpc_low_effort(self):
        good = {"lqr": sweep(1, b=5000, j=2.5), "mpc": sweep(2, b=3000, j=1.5), "smc": sweep(3, b=5200, j=2.6)}
        self.assertTrue(F.rule_mpc_low_effort(good).holds)
        bad = dict(good, mpc=sweep(2, b=3000, j=3.0))  # lowest brake but highest jerk
        self.assertFalse(F.rule_mpc_low_effort(bad).holds)

    def test_smc_slowest(self):
        good = {"lqr": sweep(1, t=1.2), "mpc": sweep(2, t=0.8), "smc": sweep(3, t=1.6)}
        self.assertTrue(F.rule_smc_slowest(good).holds)
        bad = dict(good, smc=sweep(3, t=1.0))  # SMC second
        self.assertFalse(F.rule_smc_slowest(bad).holds)

    def test_mpc_peak_brake(self):
        # Fronts: t_sync and v_loss move together here, so every front is its fastest run;
        # spread the peak only so the medians are defined by many runs.
        def s(seed, p):
            rng = random.Random(seed)
            rows = []
            for i in range(60):
                t = 1.0 + 0.01 * i
                rows.append(run(t_sync=t, v_loss=2.0 - t, peak=p * math.exp(rng.gauss(0, 0.05))))
            return rows
        self.assertTrue(F.rule_mpc_peak_brake({"mpc": s(1, 15000.0), "smc": s(2, 5000.0)}).holds)
        self.assertFalse(F.rule_mpc_peak_brake({"mpc": s(1, 5200.0), "smc": s(2, 5000.0)}).holds)
        self.assertFalse(F.rule_mpc_peak_brake({"mpc": s(1, 40000.0), "smc": s(2, 5000.0)}).holds)

    def test_every_rule_has_a_quote_from_the_thesis(self):
        thesis = (HERE.parents[1] / ".." / "shared" / "spec" / "thesis.md")
        text = thesis.read_text() if thesis.is_file() else None
        for key, (src, quote) in F.QUOTES.items():
            self.assertIn(key, F.RULE_TEXT)
            self.assertTrue(src.startswith("§") or src.startswith("ch."))
            if text is not None:
                # Quotes are verbatim (apostrophes as the thesis prints them).
                self.assertIn(quote.replace("'", "’") if quote.replace("'", "’") in text else quote, text, key)


if __name__ == "__main__":
    unittest.main()
