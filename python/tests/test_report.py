"""Tests of the study report (difflock.plot, entry python/difflock_report.py) and of
difflock.plot.trace/tradeoffs on a synthetic study directory (a test fixture).

Run: /usr/bin/python3 -m unittest discover -s python/tests
CTest splits them so that they run in parallel on one report drawn once (report_fixture.py):
report_python (ReportTest and the findings rules), report_workers_traces and
report_workers_others (WorkersTest), report_chromium (ChromiumTest). The Chromium test runs when Debian's chromium is installed
(scripts/setup.sh installs it); set DIFFLOCK_REQUIRE_CHROMIUM=1 to make its absence a
failure instead of a skip.
"""

from __future__ import annotations

import csv
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import types
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import numpy as np  # noqa: E402

import difflock.plot  # noqa: E402
from difflock.plot import _common as C  # noqa: E402
from difflock.plot import departures, estimator, findings  # noqa: E402
from difflock.plot import report as rep  # noqa: E402
from report_fixture import fixture  # noqa: E402
from synthetic_study import write_synthetic_study  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        p = shutil.which(name)
        if p:
            return p
    return None


def _fixture():
    """(study, report.html, figures, findings) of the shared fixture, as make_report
    returned them (the figures and findings rebuilt from fixture.json)."""
    rec = fixture()
    figs = [C.Figure(**dict(f, path=Path(f["path"]) if f["path"] else None)) for f in rec["figures"]]
    finds = [findings.Finding(**f) for f in rec["findings"]]
    return Path(rec["study"]), Path(rec["html"]), figs, finds


class ReportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.study, cls.html, cls.figures, cls.findings = _fixture()

    def test_every_figure_made_and_png_non_empty(self):
        missing = [(f.name, f.missing) for f in self.figures if f.path is None]
        self.assertEqual(missing, [])
        self.assertEqual(len(self.figures), 15)
        for f in self.figures:
            data = f.path.read_bytes()
            self.assertTrue(data.startswith(PNG_MAGIC), f.name)
            self.assertGreater(len(data), 5000, f.name)

    def test_verdicts_follow_the_data(self):
        # The fixture is built so that these claims hold (synthetic_study.py).
        v = {f.claim: f.verdict for f in self.findings if f.variant == "study grids, extensions on"}
        self.assertEqual(v[findings.CLAIMS["mpc_fastest_split"]], "holds")
        self.assertEqual(v[findings.CLAIMS["lqr_worse_gravel"]], "holds")
        self.assertEqual(v[findings.CLAIMS["zero_more_loss_split"]], "holds")
        self.assertEqual(v[findings.CLAIMS["driver_hold_brake_gravel"]], "holds")
        self.assertEqual(v[findings.CLAIMS["limit_only_well"]], "holds")
        self.assertEqual(v[findings.CLAIMS["mpc_peak_brake_gravel"]], "holds")
        # The fixture makes brake and engine impulse proportional to t_sync: no trade-off.
        self.assertEqual(v[findings.CLAIMS["no_tradeoff"]], "holds")
        for f in self.findings:
            self.assertTrue(f.quote, f.claim)  # every rule quotes the thesis
        text = self.html.read_text()
        self.assertIn("Departures from the thesis", text)
        # Issue 16's campaign: its table, the gravel-only table of the goals, the figure.
        self.assertIn("<h2>Robustness campaign</h2>", text)
        self.assertIn("<h3>Gravel runs", text)

    def test_verdict_can_fail(self):
        with tempfile.TemporaryDirectory() as d:
            study = write_synthetic_study(Path(d) / "s", mpc_fastest=False)
            f = [x for x in findings.findings_for(study) if x.claim == findings.CLAIMS["mpc_fastest_split"]][0]
            self.assertEqual(f.verdict, "does not hold")
            self.assertIn("t_sync LQR/MPC", f.measured)

    def test_engine_above_driver_detected(self):
        with tempfile.TemporaryDirectory() as d:
            study = write_synthetic_study(Path(d) / "s")
            p = study / "representative" / "gravel" / "smc" / "trace.csv"
            lines = p.read_text().splitlines()
            h = lines[0].split(",")
            qi = h.index("req_T_e")
            out = [lines[0]]
            for line in lines[1:]:
                c = line.split(",")
                c[qi] = "9000"  # above the driver's 8000 N m
                out.append(",".join(c))
            p.write_text("\n".join(out) + "\n")
            f = [x for x in findings.findings_for(study) if x.claim == findings.CLAIMS["limit_only_well"]][0]
            self.assertEqual(f.verdict, "does not hold")
            self.assertIn("= 1000 N m", f.measured)

    def test_estimator_with_transformed_columns(self):
        with tempfile.TemporaryDirectory() as d:
            study = write_synthetic_study(Path(d) / "s")
            p = study / "estimator" / "trace.csv"
            lines = p.read_text().splitlines()
            h = lines[0].split(",")
            idx = [h.index(f"est_F_{i}") for i in range(1, 5)]
            keep = [i for i in range(len(h)) if i not in idx]
            out = [",".join([h[i] for i in keep] + ["est_force_avg_N", "est_force_ia_N",
                                                    "est_force_iw_front_N", "est_force_iw_rear_N", "lock_ia"])]
            for k, line in enumerate(lines[1:]):
                c = line.split(",")
                f = [float(c[i]) for i in idx]
                tr = [sum(f) / 4, (f[0] + f[1]) / 2 - (f[2] + f[3]) / 2, f[0] - f[1], f[2] - f[3]]
                out.append(",".join([c[i] for i in keep] + [repr(x) for x in tr] + ["1" if k > 200 else "0"]))
            p.write_text("\n".join(out) + "\n")
            notes = estimator.fig_estimator(study, Path(d) / "est.png")
            self.assertEqual(len(notes), 4, notes)
            self.assertTrue((Path(d) / "est.png").stat().st_size > 5000)
            # Window 2.0-4.5 s (activation to the last lock); the IA estimate is dropped once
            # the IA locks (k > 200, t > 4 s): samples k = 100..200.
            self.assertIn("over 101 samples", notes[1])
            self.assertIn("over 126 samples", notes[2])  # k = 100..225

    def test_tradeoff_detected(self):
        with tempfile.TemporaryDirectory() as d:
            study = write_synthetic_study(Path(d) / "s")
            p = study / "sweeps" / "split_mu" / "smc" / "runs.csv"
            rows = difflock.plot.load_runs(p)
            text = p.read_text().splitlines()
            header = text[0].split(",")
            ti, bi = header.index("t_sync_s"), header.index("brake_impulse_Nms")
            out = [text[0]]
            for line in text[1:]:
                c = line.split(",")
                if c[ti]:
                    c[bi] = repr(1e5 / float(c[ti]))  # faster -> more brake: a trade-off
                out.append(",".join(c))
            p.write_text("\n".join(out) + "\n")
            self.assertEqual(len(rows), 125)
            f = [x for x in findings.findings_for(study) if x.claim == findings.CLAIMS["no_tradeoff"]][0]
            self.assertEqual(f.verdict, "does not hold")
            self.assertIn("SMC/split_mu/brake_impulse_Nms", f.measured)

    def test_departures_table_measures_with_and_without(self):
        with tempfile.TemporaryDirectory() as d:
            study = Path(d)
            rows = lambda ts: [{"synchronized": "true" if t else "false", "t_sync_s": t or "",
                                "v_loss_mps": 0.1 * t if t else ""} for t in ts]
            for sub, ts in (("reproduction/printed/sweeps/gravel/smc", [1.0, 2.0, 3.0, None]),
                            ("departures/smc_boundary_layer/gravel/smc", [2.0, 4.0, None, None])):
                (study / sub).mkdir(parents=True)
                with (study / sub / "runs.csv").open("w") as f:
                    f.write("synchronized,t_sync_s,v_loss_mps\n")
                    for r in rows(ts):
                        f.write(f"{r['synchronized']},{r['t_sync_s']},{r['v_loss_mps']}\n")
            (study / "study.json").write_text(json.dumps({"departures": [{
                "name": "smc_boundary_layer", "option": "smc.phi_radps", "thesis": "0.25", "extension": "2.5",
                "description": "phi", "pairs": [{"road": "gravel", "controller": "smc",
                                                 "without": "reproduction/printed/sweeps/gravel/smc",
                                                 "with": "departures/smc_boundary_layer/gravel/smc"}]}]}))
            t = departures.departures_table(study)
            self.assertEqual(len(t), 1)
            self.assertEqual(t[0]["option"], "smc.phi_radps")
            self.assertEqual(t[0]["without"][:3], (3, 4, 2.0))
            self.assertEqual(t[0]["with"][:3], (2, 4, 3.0))
            self.assertAlmostEqual(t[0]["with"][3], 0.3)

    def test_empty_study_lists_everything_missing(self):
        with tempfile.TemporaryDirectory() as d:
            html_path, figures, findings = rep.make_report(Path(d))
            self.assertTrue(html_path.is_file())
            self.assertTrue(all(f.path is None and f.missing for f in figures))
            self.assertTrue(all(f.verdict == "no data" for f in findings))
            text = html_path.read_text()
            self.assertIn("Missing figures", text)
            self.assertIn("no data", text)

    def test_pareto_matches_brute_force(self):
        rng = random.Random(5)
        for _ in range(300):
            n = rng.randint(0, 40)
            pts = [(rng.randint(0, 6) * 0.5, rng.randint(0, 6) * 0.25) for _ in range(n)]
            brute = [i for i, p in enumerate(pts)
                     if not any(q[0] <= p[0] and q[1] <= p[1] and q != p for q in pts)]
            self.assertEqual(sorted(C.pareto_2d(pts)), brute)

    def test_partial_study(self):
        # With one worker (make_figures' sequential path): what is absent is listed as
        # missing, what is present is drawn as in the full study.
        parallel = {f.name: f for f in self.figures}
        with tempfile.TemporaryDirectory() as d:
            study = write_synthetic_study(Path(d) / "s")
            for part in ("engine_modes", "representative", "sweeps", "robustness"):
                shutil.rmtree(study / part)
            (study / "coupling.json").unlink()
            old = os.environ.get("DIFFLOCK_REPORT_JOBS")
            os.environ["DIFFLOCK_REPORT_JOBS"] = "1"
            try:
                _, figures, finds = rep.make_report(study)
            finally:
                if old is None:
                    del os.environ["DIFFLOCK_REPORT_JOBS"]
                else:
                    os.environ["DIFFLOCK_REPORT_JOBS"] = old
            made = {f.name for f in figures if f.path is not None}
            self.assertEqual(made, {"fig5_1_estimator", "brake_actuator_map"})
            for f in figures:
                if f.path is not None:
                    self.assertEqual(f.path.read_bytes(), parallel[f.name].path.read_bytes(), f.name)
                    self.assertEqual(f.notes, parallel[f.name].notes, f.name)
                else:
                    self.assertTrue(f.missing, f.name)
            nodata = {f.claim for f in finds if f.verdict == "no data"}
            self.assertIn(findings.CLAIMS["zero_more_loss_split"], nodata)
            self.assertIn(findings.CLAIMS["mpc_fastest_split"], nodata)

    def test_html_embeds_every_figure(self):
        text = self.html.read_text()
        self.assertEqual(len(re.findall(r'<img class="figure"', text)), 15)
        self.assertNotIn('src="figures/', text)  # self-contained

    def test_api_trace_draws_the_study_figure(self):
        # difflock.plot.trace on a run directory draws Fig. 5.2 exactly as the report does.
        with tempfile.TemporaryDirectory() as d:
            run = self.study / "representative" / "split_mu" / "lqr"
            out = Path(d) / "t.png"
            fig = difflock.plot.trace(run, title="LQR on the split-friction uphill road", out=out)
            self.assertEqual(out.read_bytes(), (self.study / "figures" / "fig5_2_lqr_split_mu.png").read_bytes())
            # The same run as a Result-like object (numpy columns, config text) draws the same data.
            tr = difflock.plot.load_trace(run / "trace.csv")
            result = types.SimpleNamespace(
                trace={k: np.asarray(v) for k, v in tr.items()},
                metrics=json.loads((run / "metrics.json").read_text()),
                config=(run / "config.toml").read_text())
            fig2 = difflock.plot.trace(result)
            self.assertEqual(len(fig.axes), len(fig2.axes))
            for a, b in zip(fig.axes, fig2.axes):
                self.assertEqual(len(a.lines), len(b.lines))
                for la, lb in zip(a.lines, b.lines):
                    np.testing.assert_array_equal(np.asarray(la.get_xdata(), float), np.asarray(lb.get_xdata(), float))
                    np.testing.assert_array_equal(np.asarray(la.get_ydata(), float), np.asarray(lb.get_ydata(), float))
            self.assertIn("run", fig2._suptitle.get_text())  # no controller in that config.toml
            with self.assertRaises(TypeError):
                difflock.plot.trace(42)
            with self.assertRaises(difflock.plot.MissingData):
                difflock.plot.trace(Path(d) / "absent")
            C.plt().close("all")

    def test_api_tradeoffs_draws_the_study_figure(self):
        # Rows of all three split-mu sweeps, shuffled and as text (csv.DictReader's), give Fig. 5.5.
        rows = []
        for c in ("smc", "lqr", "mpc"):
            with (self.study / "sweeps" / "split_mu" / c / "runs.csv").open(newline="") as f:
                rows += list(csv.DictReader(f))
        with tempfile.TemporaryDirectory() as d:
            out = Path(d) / "p.png"
            title = "Controller trade-offs on the split-friction uphill road (lines: lower-left fronts)"
            difflock.plot.tradeoffs(rows, title=title, out=out)
            self.assertEqual(out.read_bytes(), (self.study / "figures" / "fig5_5_split_mu.png").read_bytes())
            fig = difflock.plot.tradeoffs([dict(r, run=int(r["run"])) for r in rows])
            self.assertIn("split_mu", fig._suptitle.get_text())
            with self.assertRaises(difflock.plot.MissingData):
                difflock.plot.tradeoffs([])
            C.plt().close("all")

    def test_families_listed_once(self):
        names = [spec.name for spec, _ in rep._registry()]
        self.assertEqual(names, [f.name for f in self.figures])  # report order, no duplicates
        self.assertEqual(len(set(names)), len(names))


class WorkersTest(unittest.TestCase):
    """Figures do not depend on the number of workers: each figure drawn in this process,
    the way DIFFLOCK_REPORT_JOBS=1 draws it (make_figures calls _make_figure one after the
    other), equals the fixture's, drawn by the parallel workers, byte for byte and note for
    note. Two tests, the trace figures and the rest, so CTest runs them in parallel."""

    TRACES = ("fig5_2_lqr_split_mu", "fig5_3_mpc_split_mu", "fig5_4_smc_split_mu",
              "rep_lqr_gravel", "rep_mpc_gravel", "rep_smc_gravel")

    def _compare(self, names):
        study, _, figures, _ = _fixture()
        parallel = {f.name: f for f in figures}
        with tempfile.TemporaryDirectory() as d:
            for name in names:
                out = Path(d) / f"{name}.png"
                notes, missing = rep._make_figure((name, str(study), str(out)))
                self.assertIsNone(missing, name)
                self.assertEqual(notes, parallel[name].notes, name)
                self.assertEqual(out.read_bytes(), parallel[name].path.read_bytes(), name)

    def test_trace_figures_one_worker_equals_parallel(self):
        self._compare(self.TRACES)

    def test_other_figures_one_worker_equals_parallel(self):
        names = [f.name for f in _fixture()[2] if f.name not in self.TRACES]
        self.assertEqual(len(names), 9)
        self._compare(names)


class ChromiumTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.study, cls.html, cls.figures, cls.findings = _fixture()

    @unittest.skipUnless(chromium() or os.environ.get("DIFFLOCK_REQUIRE_CHROMIUM"), "chromium not installed")
    def test_opens_in_headless_chromium(self):
        exe = chromium()
        self.assertIsNotNone(exe, "DIFFLOCK_REQUIRE_CHROMIUM is set but chromium is missing")
        with tempfile.TemporaryDirectory() as profile:
            shot = Path(profile) / "shot.png"
            common = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                      "--no-first-run", "--disable-background-networking",
                      "--disable-component-update", "--disable-sync", "--disable-extensions",
                      f"--user-data-dir={profile}", "--virtual-time-budget=10000"]
            url = self.html.resolve().as_uri()
            dom = subprocess.run(common + ["--enable-logging=stderr", "--v=0", "--dump-dom", url],
                                 capture_output=True, text=True, timeout=120)
            self.assertEqual(dom.returncode, 0, dom.stderr[-2000:])
            m = re.search(r'data-figures="(\d+)/(\d+)"', dom.stdout)
            self.assertIsNotNone(m, "the page's load script did not run")
            self.assertEqual(m.group(1), m.group(2))
            self.assertEqual(int(m.group(2)), 15)
            # Console errors of the page (Chromium logs them as "CONSOLE" lines).
            console_errors = [l for l in dom.stderr.splitlines()
                              if "CONSOLE" in l and ("Uncaught" in l or "Error" in l)]
            self.assertEqual(console_errors, [])
            res = subprocess.run(common + [f"--screenshot={shot}", "--window-size=1280,4000", url],
                                 capture_output=True, text=True, timeout=120)
            self.assertEqual(res.returncode, 0, res.stderr[-2000:])
            data = shot.read_bytes()
            self.assertTrue(data.startswith(PNG_MAGIC))
            self.assertGreater(len(data), 20000)


if __name__ == "__main__":
    unittest.main()
