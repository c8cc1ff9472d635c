"""difflock.plot.robustness on a synthetic robustness/ directory (issue 16 items 4, 5).

Imported from the source tree: difflock.plot needs neither the native module nor a build."""

import os
import sys
import tempfile
import unittest
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from difflock.plot import robustness  # noqa: E402 (after the path it needs)

SUMMARY = """class,variant,controller,runs,activated,synchronized,released,success_rate,ci_lo,ci_hi,resolved_rate,within_limit_rate,median_t_sync_s,median_v_loss_mps,failures
default,smc,smc,40,38,30,0,0.789,0.637,0.889,0.789,0.5,1.2,0.3,"timeout 8"
default,smc+driver,smc,40,38,28,2,0.737,0.580,0.850,0.789,0.5,1.1,0.2,"aborted:spin_gone 2; timeout 8"
random,smc,smc,100,95,70,0,0.737,0.641,0.814,0.737,0.4,1.5,0.4,"stopped 25"
random,smc+driver,smc,100,95,66,4,0.695,0.597,0.777,0.737,0.4,1.4,0.3,"aborted:spin_gone 4; stopped 25"
"""


def _authority() -> str:
    lines = ["dead_time_s,lag_s,rate_limit_Nm_per_s,runs,activated,within_limit,rate,ci_lo,"
             "ci_hi,meets,meets_with_ci"]
    for d in (0.0, 0.025, 0.05):
        for lag in (0.01, 0.06, 0.15):
            for rl in (5e4, 2e5):
                rate = max(0.0, 1.0 - 4 * d - 2 * lag)
                lines.append(f"{d},{lag},{rl},30,30,{round(30 * rate)},{rate},0,1,"
                             f"{'true' if rate >= 0.95 else 'false'},false")
    return "\n".join(lines) + "\n"


BY_ROAD = """class,variant,controller,road,runs,activated,synchronized,released,success_rate,ci_lo,ci_hi,within_limit_rate,median_t_sync_s,median_v_loss_mps,failures
default,smc,smc,gravel,20,18,17,0,0.944,0.742,0.990,0.5,1.2,0.3,"timeout 1"
default,smc,smc,patch,10,9,9,0,1,0.701,1,0.5,1.2,0.3,""
slow,smc,smc,gravel,20,15,12,0,0.8,0.548,0.930,0.4,1.5,,"stopped 3"
random,smc,smc,gravel,50,40,30,0,0.75,0.6,0.86,0.4,1.5,0.4,"stopped 10"
"""


class GravelTable(unittest.TestCase):
    def test_lists_the_gravel_rows_of_the_default_and_slow_brakes_only(self):
        with tempfile.TemporaryDirectory() as tmp:
            study = Path(tmp)
            self.assertEqual(robustness.gravel_table_html(study), "")  # no campaign: nothing
            (study / "robustness").mkdir()
            (study / "robustness" / "by_road.csv").write_text(BY_ROAD)
            table = robustness.gravel_table_html(study)
            self.assertEqual(table.count("<tr>"), 3)  # header, default and slow gravel
            self.assertIn("0.944 [0.742, 0.990]", table)
            self.assertIn("<td>-</td>", table)  # an empty median stays visibly empty
            self.assertNotIn("stopped 10", table)  # the random class is left out
            self.assertNotIn("patch", table)


GOALS = """class,variant,controller,role,runs,activated,synchronized,success_rate,ci_lo,ci_hi,goal_rate,meets,meets_with_ci,median_t_sync_s,median_v_loss_mps,max_overspeed_mps,failures
default,mpc_act,mpc_act,best_new,150,121,120,0.9917,0.9547,0.9985,0.99,true,false,1.6,0.378,0.69,"road_end 1"
slow,lqr+driver,lqr,best_thesis,150,118,100,0.8475,0.7717,0.9013,0.95,false,false,4.35,-0.065,0.43,"stopped 3"
"""


class GoalsTable(unittest.TestCase):
    def test_lists_every_row_with_its_verdict(self):
        with tempfile.TemporaryDirectory() as tmp:
            study = Path(tmp)
            self.assertEqual(robustness.goals_table_html(study), "")  # no goal check: nothing
            (study / "robustness").mkdir()
            (study / "robustness" / "goals.csv").write_text(GOALS)
            table = robustness.goals_table_html(study)
            self.assertEqual(table.count("<tr>"), 3)  # header and both rows
            self.assertIn("0.992 [0.955, 0.999]", table)
            self.assertIn("<td>yes</td>", table)  # the rate meets 0.99, its lower bound not
            self.assertIn("<td>no</td>", table)
            self.assertIn("<td>best_thesis</td>", table)


class RobustnessFigures(unittest.TestCase):
    def test_writes_both_figures(self):
        with tempfile.TemporaryDirectory() as tmp:
            study = Path(tmp) / "study"
            (study / "robustness").mkdir(parents=True)
            (study / "robustness" / "summary.csv").write_text(SUMMARY)
            (study / "robustness" / "authority.csv").write_text(_authority())
            out = Path(tmp) / "figures"
            paths = robustness.robustness_figures(study, out)
            self.assertEqual([p.name for p in paths],
                             ["robustness_campaign.png", "authority_map.png"])
            for p in paths:
                self.assertEqual(p.read_bytes()[:8], b"\x89PNG\r\n\x1a\n")
                self.assertGreater(p.stat().st_size, 5000)
            self.assertEqual(sorted(x.name for x in out.iterdir()),
                             ["authority_map.png", "robustness_campaign.png"])  # no temporaries

    def test_study_without_campaign_gives_nothing(self):
        with tempfile.TemporaryDirectory() as tmp:
            self.assertEqual(robustness.robustness_figures(Path(tmp), Path(tmp) / "f"), [])
            self.assertFalse((Path(tmp) / "f").exists())


if __name__ == "__main__":
    unittest.main()
