"""Reading training runs and drawing the paper-style results: learning curves, a summary table
with bootstrap intervals, and performance/score maps.

matplotlib is imported only inside the drawing functions, so importing this package stays light.
"""

from startcurriculum.report.curves import write_report
from startcurriculum.report.maps import plot_maps
from startcurriculum.report.runs import Run, find_runs, group_runs, load_run, method_label

__all__ = [
    "Run",
    "find_runs",
    "group_runs",
    "load_run",
    "method_label",
    "plot_maps",
    "write_report",
]
