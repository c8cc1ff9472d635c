"""difflock.plot: the thesis's figures for one run or a sweep, and the study report.

    import difflock.plot
    difflock.plot.trace(result)            # Figs. 5.2-5.4 of one run -> matplotlib Figure
    difflock.plot.trace("runs/split")      # ... of a `difflock simulate --out` directory
    difflock.plot.tradeoffs(rows)          # Figs. 5.5/5.6 from runs.csv rows -> Figure
    difflock.plot.report.make_report(dir)  # the whole study report (`difflock report DIR`)

Needs numpy and matplotlib only (Debian's python3-matplotlib), not difflock's native
module; reading trace.mat needs scipy. The public functions draw with pyplot and leave the
backend as it is (a notebook shows the figure); `out=` also saves a PNG.

One module per figure family, each with the study's figures in figures():
  coupling        Fig. 2.10, coupling against k
  roads           Fig. 4.1, road friction
  estimator       Fig. 5.1, tire-force estimator
  traces          Figs. 5.2-5.4, one run over time (trace())
  tradeoffs       Figs. 5.5/5.6, trade-offs and fronts (tradeoffs())
  engine_modes    Fig. 5.7, the SMC's engine-torque modes
  brake_actuator  the brake-actuator sensitivity map
and the tables: findings (the thesis's claims, rules in findings_rules), departures.
report.FAMILIES lists the families the report draws, in order.
"""

from ._common import MissingData, load_runs, load_trace
from .traces import load_trace_mat, trace
from .tradeoffs import tradeoffs

__all__ = ["MissingData", "load_runs", "load_trace", "load_trace_mat", "trace", "tradeoffs"]
