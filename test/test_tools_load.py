"""``blind-search-ik load`` end to end, briefly: the node and the load roles as processes of
their own, the report's counts (every target answered exactly once, the node exits cleanly).
Its pass marks are timing figures (a benchmark's): a 4 s run is too short to meet the
window and memory marks, so the run ends with status 1 and the report says which failed."""

import ast
import os
import signal
import subprocess
import sys

ENV = dict(os.environ)


def _report(text: str) -> dict:
    out = {}
    for line in text.splitlines():
        key, sep, value = line.partition(": ")
        if sep and key and " " not in key:
            out[key] = value
    return out


def test_a_short_load_run_answers_every_target_once_and_stops_the_node_cleanly():
    """50 targets/s for 4 s, compute_ik at 5 Hz with one caller killed mid-call, parameters
    changed every second: targets are answered, none twice (solved, or on a loaded machine
    superseded or stale); the node exits with 0 and no traceback; the report ends with the
    pass marks."""
    cmd = [sys.executable, "-m", "blind_search_ik.tools.cli", "load", "--rate", "50",
           "--call-rate", "5", "--duration", "4", "--warmup", "2", "--kills", "1",
           "--domain", str(100 + os.getpid() % 90)]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=300,
                         env=ENV, cwd="/")
    r = _report(run.stdout)
    assert run.returncode in (0, 1), run.stdout + run.stderr
    assert r["node_exit_code"] == "0" and r["node_stderr_tracebacks"] == "0", run.stdout
    sent, answered = int(r["targets_sent"]), int(r["targets_answered"])
    # how many targets the sender managed in 4 s is a rate (on a busy machine a few dozen of
    # the 200 asked), and answers may be in flight when the 4 s end: the tool's own pass marks
    # judge both; here every answer is to a target sent, and none comes twice
    assert 0 < answered <= sent
    assert r["targets_answered_twice"] == "0"
    codes = ast.literal_eval(r["target_codes"])
    # on a loaded machine some are superseded (PREEMPTED) or too old when taken (a stale
    # target, INVALID_GOAL_CONSTRAINTS): outcomes of the load, not failures of the tool
    assert set(codes) <= {"SUCCESS", "PREEMPTED", "INVALID_GOAL_CONSTRAINTS"}, codes
    assert sum(codes.values()) == answered and codes.get("SUCCESS", 0) > 0
    assert int(r["calls_answered"]) <= int(r["calls_sent"])
    assert r["parameter_changes_accepted"] == r["parameter_changes"]
    assert ("pass marks: OK" in run.stdout) == (run.returncode == 0)


def test_a_process_that_ignores_sigint_is_killed_and_never_left_running():
    """The tool ends each of its processes within a bound whatever the load: one that ignores
    SIGINT is SIGKILLed after the wait, and the tool goes on (a wait that raised would leave
    the rest running, holding the pipes of whoever runs the tool)."""
    from blind_search_ik.tools.load import _end

    code = ("import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); "
            "print('ignoring', flush=True); time.sleep(600)")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ignoring"  # its handler is in place
    assert _end(proc, limit=0.2) == -9
    assert proc.poll() == -9
    quick = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    assert _end(quick, signal.SIGTERM) == -signal.SIGTERM  # ends on the signal itself
