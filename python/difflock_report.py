#!/usr/bin/python3
"""difflock study report: PNG figures and a self-contained report.html.

Usage:  /usr/bin/python3 difflock_report.py STUDY_DIR      (what `difflock report DIR` runs)

The report is the package difflock.plot (python/difflock/plot/, one module per figure
family; difflock.plot.report draws it). This file is the entry point the CLI starts.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from difflock.plot.report import main, make_report  # noqa: E402,F401

if __name__ == "__main__":
    sys.exit(main(sys.argv))
