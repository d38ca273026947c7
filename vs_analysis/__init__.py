"""vs_analysis: MCAP runs of the suite -> one history table -> the paper's figures (Eq. 14-18).

    from vs_analysis import load_history, compute_figures
    h = load_history("runs/e1/run.mcap")
    figures = compute_figures(h)          # the same dict that vs-analyze writes as JSON
    h.topics()                            # what the recording holds
    h.table("/servo/status")              # one topic as numpy columns (fields flattened: position_error.x ...)
    h.dataframe("/servo/status")          # the same as a pandas DataFrame indexed by sim time [s] (needs pandas)
"""
from .history import History, MissingTopicError, load_history
from .metrics import compute_figures, rms, settling_time

__all__ = ["History", "MissingTopicError", "load_history", "compute_figures", "rms", "settling_time"]
