#!/usr/bin/env python3
"""Generate the tables of docs/RELIABILITY.md (with its summary's reliability counts) from their sources:

* bad input: the case tables of tests/graph/test_reliability_bad_input.py (every case is sent BURST times);
* across hosts: benchmarks/results/netns_e1.json (written by scripts/netns_sweep.py, with provenance);
* ``make test`` runs on fresh clones: docs/reliability_runs.json (one record per scripts/test_runs.py call).
* the summary's one-line summaries of the kills (``readme_faults``, from benchmarks/results/faults.json) and of
  the netns sweep (``readme_netns``, from netns_e1.json).

    .venv/bin/python scripts/reliability_doc.py          # rewrite the generated blocks
    .venv/bin/python scripts/reliability_doc.py --check  # exit 1 if a block is out of date

Each block sits between ``<!-- generated:NAME -->`` and ``<!-- /generated:NAME -->``.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import sys
from pathlib import Path

from vs_interfaces.provenance import DocsBlockError, replace_block_text

REPO = Path(__file__).resolve().parent.parent
DOC = REPO / "docs" / "RELIABILITY.md"
README = REPO / "docs" / "RELIABILITY.md"
NETNS = REPO / "benchmarks" / "results" / "netns_e1.json"
#: the same run on a loaded machine (scripts/netns_sweep.py --cases base_load22 --out ...)
NETNS_LOADED = REPO / "benchmarks" / "results" / "netns_e1_loaded.json"
RUNS = REPO / "docs" / "reliability_runs.json"
WORKSPACE = REPO / "benchmarks" / "results" / "workspace_faults.json"
FAULTS = REPO / "benchmarks" / "results" / "faults.json"
PY312 = REPO / "benchmarks" / "results" / "setup_py312.json"
RESPAWN_LOOP = REPO / "benchmarks" / "results" / "respawn_loop.json"
SERVO_README = REPO / "vs_servo" / "README.md"
FULL_SUITE_ARGS = "-q"  # a run with other PYTEST_ARGS is a subset (a smoke run): listed, not counted in a series


def _bad_input_module():
    path = REPO / "tests" / "graph" / "test_reliability_bad_input.py"
    sys.path.insert(0, str(REPO))  # the test imports vs_testing (the repository root, as under pytest)
    spec = importlib.util.spec_from_file_location("bad_input_tables", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def bad_input_rows() -> list[tuple[str, str, int, int]]:
    """(node, topic, kinds of bad input, messages sent) per row, from the test's tables."""
    m = _bad_input_module()
    n_js = len(m.JOINT_STATE_CASES)
    n_js_rec = len([c for c, _ in m.JOINT_STATE_CASES if c not in ("velocity_absurd_1e9", "position_absurd_1e6_rad")])
    rows = [
        ("vs-sim (realtime)", "/arm/joint_velocity_command", len(m.COMMAND_CASES)),
        ("vs-sim", "/mobile_target/w_T_m", len(m.MARKER_CASES)),
        ("vs-servo", "/recognition/pose_estimate", len(m.ESTIMATE_CASES)),
        ("vs-servo", "/stereo/joint_states", n_js),
        ("vs-servo", "/joint_states", n_js),
        ("vs-servo (goal_mode:=topic)", "/servo/goal", len(m.GOAL_CASES)),
        ("vs-servo", "/clock", len(m.CLOCK_CASES)),
        ("vs-recognition", "/stereo/{left,right}/image_raw", len(m.IMAGE_CASES)),
        ("vs-recognition", "image pairs", len(m.PAIR_CASES)),
        ("vs-recognition", "/stereo/{left,right}/camera_info", len(m.INFO_CASES)),
        ("vs-recognition", "/stereo/joint_states", n_js_rec),
        ("vs-recognition", "/clock", len(m.CLOCK_CASES)),
        ("vs-mobile-target", "/clock", len(m.CLOCK_CASES)),
    ]
    return [(node, topic, k, k * m.BURST) for node, topic, k in rows]


def bad_input_block() -> str:
    rows = bad_input_rows()
    lines = ["| node | topic | kinds (cases) | messages | ≥ 10 kinds |", "|---|---|---|---|---|"]
    for node, topic, k, n in rows:
        lines.append(f"| {node} | `{topic}` | {k} | {n} | {'yes' if k >= 10 else '**no**'} |")
    short = [f"`{t}` {k}" for _n, t, k, _m in rows if k < 10]
    lines += [
        "",
        f"{len(rows)} rows, {sum(k for *_x, k, _m in rows)} cases, {sum(m for *_x, m in rows)} messages; "
        + (f"fewer than 10 kinds: {', '.join(short)}." if short else "every row has ≥ 10 kinds."),
    ]
    return "\n".join(lines)


def readme_counts_block() -> str:
    rows = bad_input_rows()
    under = sum(1 for *_x, k, _m in rows if k < 10)
    return (
        f"{len(rows)} topic rows, {sum(k for *_x, k, _m in rows)} kinds of bad message, "
        f"{sum(m for *_x, m in rows)} messages; {len(rows) - under} rows with ≥ 10 kinds"
    )


def py312_setup_block() -> str:
    """The Python 3.12 set-up figures (RELIABILITY.md §6), from benchmarks/results/setup_py312.json."""
    doc = json.loads(PY312.read_text())
    prov, fig = doc["provenance"], doc["figures"]
    wheel, setup = fig["pybullet_sdist_build"], fig["make_setup_with_cached_pybullet"]
    return (
        f"With {fig['python']}, pybullet 3.2.7 has no wheel and pip compiles its sdist once (then caches the wheel): "
        f"on this shared 2-core machine, under load average ≈ {wheel['loadavg_at_end'][0]:.0f}, that build took "
        f"{wheel['seconds']} s, and `make setup` from a clean clone with the cached wheel {setup['seconds']} s "
        f"(`{PY312.relative_to(REPO)}`, commit {prov['git_commit'][:7]}, {prov['date'][:10]}; "
        "`scripts/record_py312_setup.py`)."
    )


def netns_block(path: Path = NETNS) -> str:
    if not path.exists():
        return f"(no results yet: run `sudo .venv/bin/python scripts/netns_sweep.py`, which writes {path.name})"
    doc = json.loads(path.read_text())
    prov, fig = doc["provenance"], doc["figures"]
    load = prov.get("load", {})
    lines = [
        "| network | exit | frames missing their command | packets dropped | settling (sim) position / "
        "orientation | final error x, y, z | image → command median / p95 / max | wall |",
        "|---|---|---|---|---|---|---|---|",
    ]
    label = {
        "onehost": "one host, UDP profile (the baseline)",
        "onehost_shm": "one host, shared memory (the default)",
        "base": "two hosts, no shaping",
    }
    for case in fig["cases"]:
        if case.startswith("base_load"):
            label[case] = f"two hosts, {case[len('base_load') :]} processes spinning beside"
    for case, r in fig["cases"].items():
        name = label.get(case) or case.replace("loss", "loss ").replace("rate", "tbf ").replace("delay", "delay ")
        name += (
            " %"
            if case.startswith("loss")
            else " kbit/s"
            if case.startswith("rate")
            else (" ms" if case.startswith("delay") else "")
        )
        if r.get("exit_code") == 3 or "frames" not in r:
            why = "; ".join(r.get("stderr_tail") or ["not run"])
            lines.append(f"| {name} | {r.get('exit_code')} | not run: {why} | | | | | |")
            continue
        st, fin, tim = r["settling"], r["final"], (r.get("timing") or {}).get("image_to_command_ms") or {}
        pos = f"{st['position_s']:.2f}" if st.get("position_s") is not None else "not within 5 mm"
        ori = f"{st['orientation_s']:.2f}" if st.get("orientation_s") is not None else "no"
        lines.append(
            f"| {name} | {r['exit_code']} | {r['missed_commands']} of {r['frames']} | "
            f"{r.get('packets_dropped_by_nft', 0)} | {pos} / {ori} s | {fin['x']:.2f}, {fin['y']:.2f}, "
            f"{fin['z']:.2f} mm | {tim.get('median', 0):.0f} / {tim.get('p95', 0):.0f} / "
            f"{tim.get('max', 0):.0f} ms | {r['wall_s']:.0f} s |"
        )
    lines += [
        "",
        f"From `{path.relative_to(REPO)}`: {fig['duration_s']:g} s of E1 per case, started at commit "
        f"{fig['started']['git_commit'][:7]} (clean: {not fig['started']['git_dirty']}), "
        f"{fig['started']['date']}; load average during the sweep {load.get('during_mean')} "
        f"(max {load.get('during_max')}) on {prov.get('cores')} cores; command `{prov.get('command')}`.",
    ]
    return "\n".join(lines)


def readme_faults_block(path: Path = FAULTS) -> str:
    """The one-line summary of the kill cases, from benchmarks/results/faults.json."""
    got = _recorded_cases(path, "tests/graph/test_reliability_faults.py", " (with `-m 'long or not long'`)")
    if isinstance(got, str):
        return got
    prov, cases = got
    stops = [r for c, r in cases.items() if c.startswith("arm_stops[")]
    kills = [r for c, r in cases.items() if c.startswith("kill[")]
    rest = [r["at_rest_s"] for r in kills if r.get("at_rest_s") is not None]
    return (
        f"the arm's speed is below 10 % {max(r['below_10pct_s'] for r in stops):.3f} s and every joint below "
        f"0.01 rad/s {max(r['at_rest_s'] for r in stops):.3f} s after the last command (sim; under `vs-run` at "
        f"rest {max(rest):.3f} s after it); `vs-run` notices within {max(r['noticed_s'] for r in kills):.3f} s wall "
        f"(`{path.relative_to(REPO)}`, commit {prov['git_commit'][:7]}, {prov['date'][:10]}, load "
        f"{prov['loadavg'][0]})"
    )


def readme_netns_block() -> str:
    """The one-line summary of the netns sweep, from benchmarks/results/netns_e1.json."""
    if not NETNS.exists():
        return f"(no results yet: run `sudo .venv/bin/python scripts/netns_sweep.py`, which writes {NETNS.name})"
    doc = json.loads(NETNS.read_text())
    prov, fig = doc["provenance"], doc["figures"]
    cases = {c: r for c, r in fig["cases"].items() if "frames" in r}

    def missed(case: str) -> str:
        r = cases.get(case)
        return f"{r['missed_commands']} of {r['frames']}" if r else "not run"

    def latency(case: str) -> str:
        med = ((cases.get(case) or {}).get("timing") or {}).get("image_to_command_ms", {}).get("median")
        return "not run" if med is None else f"{med:.0f} ms"

    return (
        f"image → command median {latency('onehost')} on one host and {latency('base')} across the link (UDP "
        f"both), {latency('onehost_shm')} with shared memory; "
        f"{missed('base')} frames missing their command with no shaping, {missed('loss1')} with 1 % and "
        f"{missed('loss5')} with 5 % packet loss, {missed('rate5000')} at a 5 Mbit/s rate limit "
        f"(`{NETNS.relative_to(REPO)}`, commit {fig['started']['git_commit'][:7]}, {fig['started']['date'][:10]}, "
        f"load average {prov.get('load', {}).get('during_mean')} on {prov.get('cores')} cores)"
    )


def _fault_row(case: str, r: dict) -> str:
    kind, victim = case.rstrip("]").split("[")
    test = "tests/graph/test_reliability_faults.py::"
    exe = "vs-record" if victim == "recorder" else f"vs-{victim}"
    if kind == "arm_stops":
        return (
            f"| SIGKILL {exe} at t ≈ 1.5 s of E1 (arm at {r['q_dot_at_fault']:.2f} rad/s) | harness, sim "
            f"`lockstep_timeout` 0.3 s | speed < 10 % after **{r['below_10pct_s']:.3f} s**; every joint < 0.01 rad/s "
            f"after **{r['at_rest_s']:.3f} s** (sim, from the last command's stamp) | — | — | "
            f"`{test}test_arm_stops_when_a_node_is_killed[{victim}]` |"
        )
    if kind == "kill":
        rest = f"at rest {r['at_rest_s']:.3f} s after the last command" if r.get("at_rest_s") is not None else "—"
        return (
            f"| SIGKILL {exe} | `vs-run --fault-hold 8` | {rest} | noticed **{r['noticed_s']:.3f} s** wall, "
            f"exit {r['exit_code']}, named | readable, {r['mcap_messages']} messages (to {r['recorded_to_s']:.2f} s, "
            f"{r['recorded_after_fault_s']:.2f} s after the last command) | "
            f"`{test}test_vs_run_kill_each_node[{victim}]` |"
        )
    if kind == "respawn":
        return (
            f"| SIGKILL {exe} with `respawn: true` | `vs-run` (`respawn_delay: 0.5`, {r['duration_s']:g} s) "
            "| — | "
            f"respawning after {r['respawning_after_s']:.3f} s wall; run completes, exit 0 | old recogniser's last "
            f"estimate {r['old_last_estimate_s']:.3f} s, new one's first recorded {r['new_first_recorded_s']:.3f} s "
            f"(generation {r['new_first_generation']}, valid {r['new_first_valid']}); {r['frames_without_command']} "
            f"frames without a command (outage {r['outage_wall_s']:.1f} s wall), {r['estimates_unrecorded']} estimates "
            f"unrecorded; TRACKING again {r['tracking_again_after_s']:.2f} s later; final \\|e_p\\| "
            f"{r['final_position_error_mm']:.1f} mm | `{test}test_vs_run_respawned_recognition_reacquires_and_the_run_"
            "completes` |"
        )
    return (
        f"| SIGSTOP {exe} | `vs-run --hang-timeout {r['hang_timeout_s']:g}` | — | noticed "
        f'{r["noticed_s"]:.2f} s wall after the SIGSTOP, exit {r["exit_code"]} naming the node ("hung?"); FAILED '
        f"printed after {r['failed_printed_s']:.1f} s | readable | `{test}test_vs_run_detects_a_hung_node[{victim}]` |"
    )


def _recorded_cases(path: Path, test: str, extra: str = "") -> tuple[dict, dict] | str:
    """(provenance, cases) of a results file the graph tests write with VS_RECORD_RESULTS=1, or the line to print
    in its place when there is none yet."""
    if not path.exists():
        return f"(no results yet: `VS_RECORD_RESULTS=1 .venv/bin/python -m pytest {test} -q`{extra} writes {path.name})"
    doc = json.loads(path.read_text())
    return doc["provenance"], doc["figures"]["cases"]


def faults_block(path: Path = FAULTS) -> str:
    got = _recorded_cases(path, "tests/graph/test_reliability_faults.py", " (with `-m 'long or not long'`)")
    if isinstance(got, str):
        return got
    prov, cases = got
    order = ("arm_stops", "kill", "respawn", "hang")
    lines = [
        "| fault | how | time to arm stop (sim) | orchestrator | MCAP / run | produced by |",
        "|---|---|---|---|---|---|",
    ]
    lines += [_fault_row(c, cases[c]) for c in sorted(cases, key=lambda c: (order.index(c.split("[")[0]), c))]
    lines += [
        "",
        f"From `{path.relative_to(REPO)}` (the tests with `VS_RECORD_RESULTS=1`): commit {prov['git_commit'][:7]} "
        f"(dirty: {prov['git_dirty']}), {prov['date']}, load {prov['loadavg']} (the last case written).",
    ]
    return "\n".join(lines)


def workspace_block(path: Path = WORKSPACE) -> str:
    got = _recorded_cases(path, "tests/graph/test_reliability_workspace.py")
    if isinstance(got, str):
        return got
    prov, cases = got
    lines = [
        "| faulty goal ᶜᵈψ_M | frames LIMIT before the switch | κ max (stop) | velocity scale at the end | "
        "\\|e_p\\| at the end | max \\|q̇\\| in the last 0.5 s | min margin to a joint limit | back in reach: settled "
        "after | final \\|e_p\\| |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for case, r in cases.items():
        lines.append(
            f"| {case.replace('_', ' ')} `{r['goal_c_psi_m']}` | {r['frames_limit']} of {r['frames_before_switch']} | "
            f"{r['kappa_max']:.1f} ({r['singularity_stop']:g}) | {r['velocity_scale_end']:.3f} | "
            f"{r['position_error_end_m'] * 1e3:.0f} mm | {r['rest_max_q_dot']:.4f} rad/s | "
            f"{r['min_joint_limit_margin_rad']:.3f} rad | {r['settled_after_switch_s']:.2f} s | "
            f"{r['final_position_error_m'] * 1e3:.2f} mm |"
        )
    lines += [
        "",
        f"From `{path.relative_to(REPO)}` (`tests/graph/test_reliability_workspace.py` with `VS_RECORD_RESULTS=1`; "
        f"vs-sim lockstep + vs-servo over DDS, the goal switched back into reach at "
        f"{next(iter(cases.values()))['t_switch_s']:.2f} s sim): commit {prov['git_commit'][:7]} "
        f"(dirty: {prov['git_dirty']}), {prov['date']}, load {prov['loadavg']}.",
    ]
    return "\n".join(lines)


def respawn_loop_block(path: Path = RESPAWN_LOOP) -> str:
    """The respawn test run in a loop (scripts/loop_test.py): outcomes and the spread of what each run measured."""
    if not path.exists():
        return (
            "(no loop recorded yet: `.venv/bin/python scripts/loop_test.py "
            "tests/graph/test_reliability_faults.py::test_vs_run_respawned_recognition_reacquires_and_the_run_completes"
            f" --runs 10 --name {path.stem}`)"
        )
    doc = json.loads(path.read_text())
    prov, runs = doc["provenance"], doc["figures"]["runs"]
    rows = [r["cases"]["respawn[recognition]"] for r in runs if "respawn[recognition]" in r["cases"]]
    n_ok = sum(r["ok"] for r in runs)

    def spread(key: str, fmt: str) -> str:
        v = sorted(float(r[key]) for r in rows)
        if not v:
            return "—"
        med = statistics.median(v)
        return f"{v[0]:{fmt}} / {med:{fmt}} / {v[-1]:{fmt}}"

    lines = [
        f"{n_ok} of {len(runs)} runs passed ({len(rows)} recorded their figures). Over the recorded runs, "
        "min / median / max:",
        "",
        "| figure | min / median / max |",
        "|---|---|",
        "| TRACKING again after the new recogniser's first estimate [s sim] | "
        f"{spread('tracking_again_after_s', '.2f')} |",
        f"| frames without a command at the respawn | {spread('frames_without_command', '.0f')} |",
        f"| estimates of the new recogniser the recorder missed | {spread('estimates_unrecorded', '.0f')} |",
        f"| outage, kill → the new node's steady answers [s wall] | {spread('outage_wall_s', '.1f')} |",
        f"| final \\|e_p\\| [mm] | {spread('final_position_error_mm', '.1f')} |",
        "| first estimate of the new GA already valid | "
        f"{sum(bool(r['new_first_valid']) for r in rows)} of {len(rows)} |",
        "",
        f"From `{path.relative_to(REPO)}` (`{prov.get('command')}`): commit {prov['git_commit'][:7]} "
        f"(dirty: {prov['git_dirty']}), {prov['date']}, load during {(prov.get('load') or {}).get('during_mean')} "
        f"mean on {prov.get('cores')} cores.",
    ]
    failed = [r for r in runs if not r["ok"]]
    for r in failed:
        lines.append(f"A failed run's last line: `{(r.get('log_tail') or ['?'])[-1]}`")
    return "\n".join(lines)


def longest_streak(oks: list[bool]) -> int:
    best = cur = 0
    for ok in oks:
        cur = cur + 1 if ok else 0
        best = max(best, cur)
    return best


def _outcome(rc: int | None) -> str:
    return "?" if rc is None else "pass" if rc == 0 else f"exit {rc}"


def test_runs_block(path: Path = RUNS) -> str:
    if not path.exists():
        return f"(no runs recorded yet: `.venv/bin/python scripts/test_runs.py [--hog 2]` appends to {path.name})"
    runs = json.loads(path.read_text())["figures"]["runs"]
    lines = [
        "| # | date (UTC) | commit | Python | hog | PYTEST_ARGS | passed | failed | errors | skipped | make test | "
        "make lint | load before / during mean / max | failed tests |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for i, r in enumerate(runs, 1):
        load = r.get("load") or {}
        before = (load.get("before") or ["?"])[0]
        failed = ", ".join(f"`{t}`" for t in r.get("failed_ids", [])) or ("—" if r.get("ok") else "(see log_tail)")
        lines.append(
            f"| {i} | {r['date']} | {r['commit'][:7]} | {r.get('python') or '?'} | {r.get('hog', 0)} | "
            f"`{r.get('pytest_args', '')}` | {r['passed']} | {r['failed']} | {r['errors']} | {r['skipped']} | "
            f"{_outcome(r.get('test_rc', r.get('rc')))} in {r.get('duration_s', 0):.0f} s | "
            f"{_outcome(r['lint_rc']) if r.get('ci') else 'not run'} | "
            f"{before} / {load.get('during_mean', '?')} / {load.get('during_max', '?')} | {failed} |"
        )
    series: dict[tuple[str, bool, str], list[bool]] = {}
    for r in runs:
        if r.get("pytest_args", FULL_SUITE_ARGS) == FULL_SUITE_ARGS:
            key = (r["commit"], r.get("hog", 0) > 0, r.get("python") or "?")
            series.setdefault(key, []).append(bool(r.get("ok")))
    lines.append("")
    if not series:
        lines.append("No full-suite run recorded yet (the rows above ran a subset of the tests).")
    for (commit, hog, python), oks in series.items():
        lines.append(
            f"- commit {commit[:7]}, Python {python}, {'with a CPU hog' if hog else 'no hog'}: {len(oks)} full runs, "
            f"{sum(oks)} passed, longest run of consecutive passes {longest_streak(oks)}."
        )
    lines.append(
        f"\nFrom `{path.relative_to(REPO)}` (written by `scripts/test_runs.py`: a fresh clone, `make setup`, "
        "`make test` -- or with `--ci` the whole `.ci/run`, make lint included --, each record with its own date "
        "and load)."
    )
    return "\n".join(lines)


def replace_block(text: str, name: str, body: str) -> str:
    markers = (f"<!-- generated:{name} -->", f"<!-- /generated:{name} -->")
    try:
        return replace_block_text(text, name, body, markers=markers)
    except DocsBlockError as e:
        raise SystemExit(str(e)) from None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args()
    changed = []
    for path, blocks in (
        (
            DOC,
            {
                "bad_input": bad_input_block(),
                "netns": netns_block(),
                "netns_loaded": netns_block(NETNS_LOADED),
                "test_runs": test_runs_block(),
                "workspace_faults": workspace_block(),
                "faults": faults_block(),
                "respawn_loop": respawn_loop_block(),
            },
        ),
        (
            README,
            {
                "reliability_counts": readme_counts_block(),
                "py312_setup": py312_setup_block(),
                "readme_faults": readme_faults_block(),
                "readme_netns": readme_netns_block(),
            },
        ),
        (SERVO_README, {"workspace_faults": workspace_block()}),
    ):
        old = path.read_text()
        new = old
        for name, body in blocks.items():
            new = replace_block(new, name, body)
        if new != old:
            changed.append(path.name)
            if not a.check:
                path.write_text(new)
    if a.check and changed:
        print(f"out of date: {changed} (run scripts/reliability_doc.py)", file=sys.stderr)
        return 1
    print(("would change " if a.check else "updated ") + (", ".join(changed) or "nothing"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
