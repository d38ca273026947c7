"""`make bench`: every benchmark of the suite in turn, each printing its own figures.

Run it on a quiet machine (2 cores: other load changes every wall-clock figure); each script prints the load
average it saw. About 15 minutes in all.
"""

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ["bench_sim.py", "bench_recognition.py", "bench_servo.py", "bench_mobile.py", "bench_graph.py"]

code = 0
for s in SCRIPTS:
    print(f"\n===== {s} =====", flush=True)
    code |= subprocess.call([sys.executable, str(HERE / s)])
sys.exit(code)
