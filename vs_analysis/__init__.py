"""vs_analysis: the experiment layer — recorded runs and experiments on the pure cores, one set of metrics.

* ``history``  — ``History`` (time × signals, what every experiment produces) and ``Recording`` (a run's MCAP
  decoded per topic, ``load_recording``).
* ``metrics``  — every figure, one definition each: the paper's (F̄ Eq. 14, ᴱ⁰Δψ Eq. 16, RMS Eq. 17-18), the
  settling time, overshoot, command reversals, recognition error, timing.
* ``report`` / ``cli`` — figures JSON, Markdown summary and plots of a run (``vs-analyze``).
* ``compare`` — two recordings compared message by message (wall-clock fields blanked).
* ``kinematic_loop`` — the servo core closed around the PA-10's kinematics (no ROS, no GA), used by tests,
  the gain tuning and the servo benchmark; ``tuning`` — the gain grid (``python -m vs_analysis.tuning``).
* ``results_doc`` — docs/RESULTS.md, README's results table and docs/DEVIATIONS.md, assembled from ``runs``
  (results.json's runs per condition), ``statistics``, ``claims`` (the paper's claims and their verdicts),
  ``tables``, ``template`` (placeholders, generated blocks, the number check), ``prose`` and ``paths``;
  ``results_plots`` — the reproduction's plots.

The paper's numbers are in ``vs_interfaces.paper``. Layering: imports vs_interfaces and the node packages' pure
cores; never vs_bringup (which runs experiments through processes and calls this package to analyse them).

    from vs_analysis import load_recording, compute_figures
    rec = load_recording("runs/e1/run.mcap")
    figures = compute_figures(rec)          # the same dict that vs-analyze writes as JSON
    rec.topics()                            # what the recording holds
    rec.table("/servo/status")              # one topic as numpy columns (fields flattened: position_error.x ...)
    rec.dataframe("/servo/status")          # the same as a pandas DataFrame indexed by sim time [s] (needs pandas)
"""

from .history import ForeignRecordingError, History, MissingTopicError, Recording, load_recording
from .metrics import compute_figures, rms, settling, settling_time

__all__ = [
    "ForeignRecordingError",
    "History",
    "MissingTopicError",
    "Recording",
    "load_recording",
    "compute_figures",
    "rms",
    "settling",
    "settling_time",
]
