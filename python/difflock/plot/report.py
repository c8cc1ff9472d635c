"""The study report: every figure family's PNGs and a self-contained report.html.

`difflock report DIR` runs python/difflock_report.py DIR, which calls main() here. Reads
the study directory written by `difflock study` and writes STUDY_DIR/figures/*.png and
STUDY_DIR/report.html (figures embedded as data: URIs, so the one file can be mailed or
archived). Every figure or finding whose data is absent is listed as missing in the report;
nothing here crashes on a partial study.

The figures come from the families listed in FAMILIES, in the report's order: each is a
module of difflock.plot with a function figures() returning (Figure, draw) pairs, draw(study,
out) saving one PNG and returning its notes (or raising MissingData). A new family is a new
module and its name in FAMILIES; nothing else here changes.

The findings table compares the thesis's claims with this study's numbers. Each verdict is
computed from the data with the rule printed beside it; nothing is tuned to agree.
"""

from __future__ import annotations

import base64
import html
import importlib
import os
import statistics
import sys
from pathlib import Path

from . import _common as C
from . import departures as D
from . import findings as F

# The figure families in report order (modules of difflock.plot with figures()).
FAMILIES = ("coupling", "roads", "estimator", "traces", "tradeoffs", "engine_modes",
            "brake_actuator", "robustness")

# The study directory layout, shown at the end of report.html.
LAYOUT = """ (written by `difflock study`; every part is optional here):

  study.json                              manifest: version, jobs, run counts, wall time of
                                          the simulation part, runs per second, the keys
                                          used for the brake-actuator map ("brake_actuator":
                                          {"lag_key": ..., "dead_time_key": ...})
  sweeps/<road>/<controller>/runs.csv     3 controllers x 125 tunings per road (Figs 5.5, 5.6)
  sweeps/<road>/<controller>/pareto.csv   the fronts of those runs (DESIGN.md section 6)
  engine_modes/<road>/<mode>/runs.csv     SMC, modes zero | driver_hold | free | limit_only (Fig 5.7)
  representative/<road>/<controller>/     trace.csv, metrics.json, config.toml of the
                                          representative tuning (Figs 4.1, 5.2-5.4)
  estimator/trace.csv, metrics.json       the run used for the estimator evaluation (Fig 5.1)
  coupling.json                           `difflock analyze coupling --format json` (Fig 2.10)
  brake_actuator/<road>/runs.csv          SMC, brake lag x dead time (sensitivity map)
  reproduction/<grid>/sweeps|engine_modes the same sweeps and modes in the reproduction
                                          profile (grid printed | bandwidth; issue 14)
  departures/<name>/<road>/<sweep>/       one departure switched on over reproduction/printed
  robustness/summary.csv, authority.csv   the robustness campaign (issue 16): success per
                                          controller variant and brake class; the actuator
                                          authority map of the best variant
  .difflock-output.json                   marker: the directory was written by difflock
                                          (`difflock report DIR` writes only into such a one)

Roads are "split_mu" and "gravel"; controllers "lqr", "mpc", "smc". runs.csv has one row
per run: run, label, scenario, controller, the tuning overrides (e.g. smc.k1), then the
metrics.json fields (synchronized, failure, t_sync_s, v_loss_mps, ...).

"""


def _registry() -> list:
    """(Figure spec, draw) of every family, in report order; fresh Figure objects each call."""
    out = []
    for name in FAMILIES:
        out += importlib.import_module(f"{__package__}.{name}").figures()
    return out


def make_figures(study: Path) -> list[C.Figure]:
    """Draws every figure of every family into STUDY/figures/ (those whose data is
    absent are returned with .missing set)."""
    fig_dir = study / "figures"
    specs = [spec for spec, _ in _registry()]
    for f in specs:
        out = fig_dir / f"{f.name}.png"
        if out.exists():
            out.unlink()  # never show a stale figure from an earlier study
    # The figures are independent: drawn in parallel worker processes (matplotlib's Agg
    # rendering is most of a study's wall time after the simulations). Each PNG is drawn by
    # the same code whatever the number of workers, so the report does not depend on it.
    # DIFFLOCK_REPORT_JOBS=1 draws them one after the other in this process.
    jobs = _report_jobs(len(specs))
    tasks = [(f.name, str(study), str(fig_dir / f"{f.name}.png")) for f in specs]
    if jobs == 1:
        results = [_make_figure(t) for t in tasks]
    else:
        import concurrent.futures
        import multiprocessing
        with concurrent.futures.ProcessPoolExecutor(
                max_workers=jobs, mp_context=multiprocessing.get_context("fork")) as pool:
            results = list(pool.map(_make_figure, tasks))
    for f, (notes, missing) in zip(specs, results):
        if missing is None:
            f.notes = notes
            f.path = fig_dir / f"{f.name}.png"
        else:
            f.missing = missing
    return specs


def _report_jobs(n_figures: int) -> int:
    env = os.environ.get("DIFFLOCK_REPORT_JOBS", "")
    if not env:
        return max(1, min(os.cpu_count() or 1, n_figures))
    if not env.isdigit() or int(env) < 1:
        print(f"difflock report: DIFFLOCK_REPORT_JOBS: expected a positive integer, got {env!r}",
              file=sys.stderr)
        sys.exit(2)
    return min(int(env), n_figures)


def _make_figure(task: tuple[str, str, str]) -> tuple[list[str], str | None]:
    """Draws one figure: (notes, None), or ([], why) when its data is missing."""
    name, study, out = task
    draw = dict((spec.name, fn) for spec, fn in _registry())[name]
    try:
        return (draw(Path(study), Path(out)) or [], None)
    except C.MissingData as e:
        return ([], str(e))


# ----------------------------------------------------------------------------- html

def _img_tag(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img class="figure" alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def _summary(study: Path) -> str:
    try:
        m = C.load_json(study / "study.json")
    except C.MissingData:
        return "<p>No study.json manifest: run counts and timings unknown.</p>"
    rows = []
    for k in ("difflock_version", "jobs", "runs", "failed_runs", "simulation_wall_s", "runs_per_s",
              "report_note"):
        if k in m:
            v = m[k]
            rows.append(f"<tr><th>{html.escape(k)}</th><td>{html.escape(f'{v:.4g}' if isinstance(v, float) else str(v))}</td></tr>")
    return "<table class='summary'>" + "".join(rows) + "</table>"


def _success_table(study: Path) -> str:
    rows = []
    for road in C.ROADS:
        for group, names, titles in (("sweeps", C.CONTROLLERS, C.CONTROLLER_TITLES),
                                     ("engine_modes", C.ENGINE_MODES, C.MODE_TITLES)):
            for n in names:
                try:
                    runs = C.load_runs(study / group / road / n / "runs.csv")
                except C.MissingData:
                    continue
                ok = C.successful(runs)
                med = lambda k: (f"{statistics.median(C.values(ok, k)):.4g}" if C.values(ok, k) else "-")
                reasons = {}
                for r in runs:
                    if r.get("synchronized") is not True:
                        reasons[str(r.get("failure"))] = reasons.get(str(r.get("failure")), 0) + 1
                top = "; ".join(f"{k} ({v})" for k, v in sorted(reasons.items(), key=lambda kv: -kv[1])[:3])
                rows.append(f"<tr><td>{C.ROAD_TITLES[road]}</td><td>{group.replace('_', ' ')}</td>"
                            f"<td>{titles.get(n, n)}</td><td>{len(ok)}/{len(runs)}</td>"
                            f"<td>{med('t_sync_s')}</td><td>{med('v_loss_mps')}</td><td>{med('jerk_rms_mps3')}</td>"
                            f"<td>{med('brake_impulse_Nms')}</td><td>{med('engine_impulse_Nms')}</td>"
                            f"<td>{html.escape(top)}</td></tr>")
    if not rows:
        return "<p class='missing'>No sweep data.</p>"
    return ("<table><tr><th>road</th><th>set</th><th>controller / mode</th><th>synchronized</th>"
            "<th>median t_sync [s]</th><th>median v_loss [m/s]</th><th>median jerk [m/s³]</th>"
            "<th>median brake impulse [N m s]</th><th>median engine impulse [N m s]</th>"
            "<th>most common failures</th></tr>" + "".join(rows) + "</table>")


_CSS = """
body{font-family:sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em 0;font-size:0.9em}
td,th{border:1px solid #bbb;padding:4px 6px;vertical-align:top;text-align:left}
th{background:#eee}
.holds{background:#d9f2d9}.doesnot{background:#f8d7d7}.nodata{background:#eee;color:#666}
img.figure{max-width:100%;border:1px solid #ddd}
.missing{color:#a00}
figure{margin:1.5em 0}
"""

# Marks the page once every figure has loaded, so a reader (and the headless-browser test)
# can tell all images decoded: data-figures="loaded/total".
_SCRIPT = """
window.addEventListener('load', function () {
  var imgs = document.querySelectorAll('img.figure');
  var ok = 0;
  imgs.forEach(function (im) { if (im.complete && im.naturalWidth > 0) ok++; });
  document.body.setAttribute('data-figures', ok + '/' + imgs.length);
  var s = document.getElementById('figstatus');
  if (s) s.textContent = ok + ' of ' + imgs.length + ' figures loaded.';
});
"""


def _fmt_summ(x: tuple) -> str:
    ok, n, t, v = x
    return f"{ok}/{n}, {t:.3g} s, {v:.3g} m/s"


def _departures_html(study: Path) -> str:
    rows = D.departures_table(study)
    if not rows:
        return "<h2>Departures from the thesis</h2><p class='missing'>no departure runs in this study</p>"
    out = ["<h2>Departures from the thesis</h2>",
           "<p>Each departure of difflock from the thesis is a named option, off in the "
           "reproduction profile. Its effect: the printed-grid reproduction without it against "
           "the same tunings with only it switched on (runs synchronized, median t_sync and "
           "v_loss of the synchronized runs).</p>",
           "<table><tr><th>departure</th><th>option</th><th>thesis</th><th>extension</th>"
           "<th>road</th><th>sweep</th><th>without (thesis)</th><th>with</th></tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(str(x))}</td>" for x in (
            r["description"], r["option"], r["thesis"], r["extension"], C.ROAD_TITLES.get(r["road"], r["road"]),
            r["controller"], _fmt_summ(r["without"]), _fmt_summ(r["with"]))) + "</tr>")
    out.append("</table>")
    return "".join(out)


def _grids_html(study: Path) -> str:
    g = D.grid_spans(study)
    if not g:
        return ""
    out = ["<h2>Grids and their nominal bandwidth</h2>",
           "<p>Nominal closed-loop bandwidth on the synchronized (IA) difference of each grid's "
           "primary weight (src/difflock/study/bandwidth.hpp): printed = Tables 4.2/4.3 as "
           "printed, bandwidth = the one rule for all three controllers (grid (b)), rescaled = "
           "the study grids of configs/grids/thesis_*.toml.</p>",
           "<table><tr><th>grid</th><th>controller</th><th>source</th><th>bandwidth span [rad/s]</th></tr>"]
    for x in g:
        out.append(f"<tr><td>{html.escape(x['grid'])}</td><td>{html.escape(x['controller'])}</td>"
                   f"<td>{html.escape(x['source'])}</td><td>{x['bandwidth_lo_radps']:.3g} .. "
                   f"{x['bandwidth_hi_radps']:.3g}</td></tr>")
    out.append("</table>")
    return "".join(out)


def _robustness_html(study: Path) -> str:
    """The campaign's table (robustness/summary.csv), one row per brake class and variant."""
    src = study / "robustness" / "summary.csv"
    if not src.is_file():
        return ""
    import csv

    with src.open(newline="") as f:
        rows = list(csv.DictReader(f))

    def num(text: str, fmt: str) -> str:
        try:
            return format(float(text), fmt)
        except ValueError:
            return "-"

    out = ["<h2>Robustness campaign</h2><p>Monte Carlo over roads, brakes, speed, grade, mass "
           "and sensor noise (robustness/report.md has the sampled ranges). Success: synchronized "
           "among activated runs, with the 95 % Wilson interval; released: ended by the driver "
           "profile's spin-gone rule.</p><table><tr><th>brakes</th><th>variant</th>"
           "<th>activated</th><th>synchronized</th><th>released</th><th>success [95 % CI]</th>"
           "<th>median t_sync (s)</th><th>median v_loss (m/s)</th><th>failures</th></tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(x)}</td>" for x in (
            r["class"], r["variant"], r["activated"], r["synchronized"], r["released"],
            f"{num(r['success_rate'], '.3f')} [{num(r['ci_lo'], '.3f')}, {num(r['ci_hi'], '.3f')}]",
            num(r["median_t_sync_s"], ".2f"), num(r["median_v_loss_mps"], ".3f"),
            r["failures"])) + "</tr>")
    out.append("</table>")
    from .robustness import goals_table_html, gravel_table_html

    out.append(gravel_table_html(study))
    out.append(goals_table_html(study))
    return "".join(out)


def write_html(study: Path, figures: list[C.Figure], findings: list[F.Finding]) -> Path:
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
             "<title>difflock study report</title><style>", _CSS, "</style></head><body>",
             "<h1>difflock: differential-lock synchronization study</h1>",
             "<p>Reproduction of the study of the thesis <i>Control Design for Differential Lock "
             "Synchronization in Heavy-Duty Trucks</i> (Chalmers 2026) on difflock's open truck "
             "model. The thesis scaled its axes for confidentiality, so only trends and orderings "
             "can be compared, not numbers.</p>",
             "<h2>Study</h2>", _summary(study),
             "<h2>Thesis findings against this study</h2>",
             "<p>Each rule quotes the thesis and makes the comparison it makes; effects are "
             "ratios B/A with 95 % bootstrap intervals and one-sided p-values "
             "(python/difflock/plot/findings_rules.py). Verdicts are computed, never adjusted.</p>",
             "<table><tr><th>claim (thesis)</th><th>runs</th><th>rule used here</th><th>measured</th>"
             "<th>verdict</th></tr>"]
    for f in findings:
        cls = {"holds": "holds", "does not hold": "doesnot"}.get(f.verdict, "nodata")
        parts.append(f"<tr><td>{html.escape(f.claim)} <small>({html.escape(f.source)})</small>"
                     + (f"<br><small><q>{html.escape(f.quote)}</q></small>" if f.quote else "")
                     + f"</td><td>{html.escape(f.variant)}</td>"
                     f"<td>{html.escape(f.rule)}</td><td>{html.escape(f.measured)}"
                     + (f"<br><i>{html.escape(f.note)}</i>" if f.note else "")
                     + f"</td><td class='{cls}'>{html.escape(f.verdict)}</td></tr>")
    parts.append("</table>")
    parts.append("<p>Where a finding does not hold, the numbers are what this model gives; "
                 "differences from the thesis come from the plant (an open Magic-Formula truck "
                 "model instead of the OEM simulator), the actuator assumptions (DESIGN.md §3.1) "
                 "and the unscaled grids, not from any adjustment of the data.</p>")
    parts.append(_departures_html(study))
    parts.append(_grids_html(study))
    parts.append("<h2>Runs</h2>")
    parts.append(_success_table(study))
    parts.append(_robustness_html(study))
    parts.append("<h2>Figures</h2><p id='figstatus'></p>")
    missing = [f for f in figures if f.path is None]
    for f in figures:
        if f.path is None:
            continue
        parts.append(f"<figure id='{f.name}'>{_img_tag(f.path, f.title)}<figcaption><b>{html.escape(f.title)}.</b> "
                     f"{html.escape(f.caption)}")
        if f.notes:
            parts.append("<ul>" + "".join(f"<li>{html.escape(n)}</li>" for n in f.notes) + "</ul>")
        parts.append("</figcaption></figure>")
    if missing:
        parts.append("<h2>Missing figures</h2><ul class='missing'>")
        parts += [f"<li>{html.escape(f.title)}: {html.escape(f.missing)}</li>" for f in missing]
        parts.append("</ul>")
    parts.append("<h2>Study directory layout</h2><pre>" + html.escape(LAYOUT) + "</pre>")
    parts.append("<script>" + _SCRIPT + "</script></body></html>")
    out = study / "report.html"
    tmp = study / f".report.html.tmp-{os.getpid()}"
    try:
        tmp.write_text("".join(parts), encoding="utf-8")
        os.replace(tmp, out)  # never leave a half-written report
    finally:
        tmp.unlink(missing_ok=True)
    return out


def make_report(study: Path) -> tuple[Path, list[C.Figure], list[F.Finding]]:
    """Writes STUDY/figures/*.png and STUDY/report.html; returns (report.html, the figures,
    the findings). Selects matplotlib's Agg backend: the report is drawn to files only."""
    import matplotlib
    matplotlib.use("Agg")
    study = Path(study)
    if not study.is_dir():
        raise C.MissingData(f"{study} is not a directory")
    figures = make_figures(study)
    findings = F.compute_findings(study)
    return write_html(study, figures, findings), figures, findings


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print("usage: difflock_report.py STUDY_DIR", file=sys.stderr)
        return 2
    try:
        out, figures, findings = make_report(Path(argv[1]))
    except MissingData as e:
        print(f"difflock report: {e}", file=sys.stderr)
        return 2
    made = sum(1 for f in figures if f.path is not None)
    print(f"difflock report: {out} ({made} of {len(figures)} figures; "
          f"{sum(1 for f in findings if f.verdict == 'holds')} of {len(findings)} findings hold, "
          f"{sum(1 for f in findings if f.verdict == 'no data')} without data)")
    for f in figures:
        if f.path is None:
            print(f"  missing {f.name}: {f.missing}")
    return 0


