"""difflock: differential-lock synchronization for heavy trucks (Python package).

The figures and the study report are in difflock.plot, which needs only numpy and
matplotlib (not the native module).
"""
