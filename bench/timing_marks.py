"""Pass marks for the node's timing: what the tests no longer assert (docs/testing.md: tests
assert outcomes and their order; speed is measured here, against a mark).

Usage (the project's .venv; no peers, no ROS graph)::

    .venv/bin/python bench/timing_marks.py                     # every mark, 3 repeats
    .venv/bin/python bench/timing_marks.py --repeats 10 --marks budget answers

Marks (each measured ``--repeats`` times; the median and the max are printed, and the mark
passes when the max is within it):

* ``refusal``: each hostile input of test_ros_hostile (``test/hostile_cases.REFUSALS``, the
  table the tests use) is refused within 1 s of being handed over, while a servo run is in
  progress: from ``publish`` returning to the stamp of the node's log line about it.
* ``exit``: the console script ``blind_search_ik_node`` exits within 1 s of SIGTERM (direct
  and servo mode) and of SIGINT (servo) under a stream of targets
  (``test_ros_process.signal_under_a_stream``, the tests' launcher): from the signal to
  the moment a thread blocked in ``wait`` sees the exit.
* ``budget``: a solve that its time budget ends (TIMED_OUT) ends within the budget plus one
  turn of the loop that checks it: the compiled solve checks the budget between calls of
  ``RESTART_CHUNK`` attempts (``core/search/compiled.py``), so the mark is ``solve_time -
  budget <= RESTART_CHUNK x one attempt's time`` (an attempt's time: ``solve_time /
  (restarts + 1)`` of that solve); the overshoot is printed in attempts and in ms too. On
  ur5 and panda, budgets 0.05 s and 0.2 s, an unreachable target, restarts and iterations
  out of reach.
* ``answers``: compute_ik (a quick question) and get_parameters each answer within 0.5 s
  while a 2 s topic solve runs (the node on its multi-threaded executor, in process); the
  topic solve must still be running when both answers are in.

Prints what it measured, where (host, CPU count, load average), when (UTC) and how often;
exits 1 when a mark is missed (or a measurement could not be made), else 0.
"""

from __future__ import annotations

import argparse
import datetime
import os
import signal
import socket
import statistics
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, REPO)
sys.path.insert(0, os.path.join(REPO, "test"))  # the tests' case tables and launchers

os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
os.environ.setdefault("ROS_LOG_DIR", os.path.join(tempfile.gettempdir(),
                                                  f"blind_search_ik_bench_logs_{os.getuid()}"))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

MARKS = ("refusal", "exit", "budget", "answers")
REFUSAL_MARK = EXIT_MARK = 1.0  # [s]
ANSWER_MARK = 0.5  # [s]
BUDGETS = (0.05, 0.2)  # [s]


class Report:
    """Pass/fail lines, one per measured figure."""

    def __init__(self):
        self.missed = []

    def line(self, name: str, samples: list, mark: float, unit: str = "s",
             what: str = "") -> None:
        if not samples:
            self.fail(name, "no sample")
            return
        ok = max(samples) <= mark
        if not ok:
            self.missed.append(name)
        print(f"{'PASS' if ok else 'FAIL'}  {name:<44} n={len(samples):<3} median "
              f"{statistics.median(samples):.3f} {unit}  max {max(samples):.3f} {unit}  "
              f"mark <= {mark:g} {unit}{what}", flush=True)

    def fail(self, name: str, why: str) -> None:
        self.missed.append(name)
        print(f"FAIL  {name:<44} {why}", flush=True)


def suite_rig(ros):
    """``rig(**parameters)`` as the suite's ``rig`` fixture gives it (test/conftest.py):
    untimed solves, no displacement or age bound, unless set; returns (factory, made)."""
    from core_helpers import UNTIMED

    made = []

    def rig(namespace=None, threaded=False, **parameters):
        if not {"timeout", "kinematics_solver_timeout"} & set(parameters):
            parameters["timeout"] = UNTIMED
        parameters.setdefault("max_joint_displacement", 0.0)
        parameters.setdefault("max_target_age", 0.0)
        made.append(ros.start(namespace, threaded=threaded, **parameters))
        return made[-1]
    return rig, made


def close_rigs(made) -> None:
    for r in made:
        r.close()
    made.clear()


def mark_refusal(ros, repeats: int, report: Report) -> None:
    import gc

    from hostile_cases import REFUSALS, RunInProgress

    rig, made = suite_rig(ros)
    with tempfile.TemporaryDirectory() as tmp_dir:
        for name, (params, build) in REFUSALS.items():
            delays = []
            try:
                for _ in range(repeats):
                    run = RunInProgress(rig, ros, **params)
                    send, words = build(run, tmp_dir)
                    run.refused(send, *words)
                    delays += run.refusal_delays
                    del send
                    close_rigs(made)
                    gc.collect()
            except AssertionError as exc:
                report.fail(f"refusal {name}", f"not measured: {str(exc)[:200]}")
                close_rigs(made)
                continue
            report.line(f"refusal {name}", delays, REFUSAL_MARK)


def mark_exit(ros, repeats: int, report: Report) -> None:
    import pytest

    from test_ros_process import signal_under_a_stream

    for mode, sig in (("direct", signal.SIGTERM), ("servo", signal.SIGTERM),
                      ("servo", signal.SIGINT)):
        name, after = f"exit {mode} {sig.name}", []
        try:
            for _ in range(repeats):
                out = signal_under_a_stream(ros, mode, sig)
                if out.returncode != 0 or "Traceback" in out.err:
                    raise AssertionError(f"exit code {out.returncode}: {out.err[-300:]}")
                after.append(out.after)
        except (Exception, pytest.skip.Exception, pytest.fail.Exception) as exc:  # a miss too
            report.fail(name, f"not measured: {str(exc)[:200]}")
            continue
        report.line(name, after, EXIT_MARK)


def mark_budget(repeats: int, report: Report) -> None:
    from blind_search_ik import BlindSearchSolver, SearchConfig, load_robot
    from blind_search_ik.core.kinematics import make_transform
    from blind_search_ik.core.robots import TOOL_DOWN
    from blind_search_ik.core.search.compiled import RESTART_CHUNK

    # tool down at the base origin: inside the reach sphere, not reachable (the wrist offset)
    T = make_transform(TOOL_DOWN, [0.0, 0.0, 0.0])
    for robot in ("ur5", "panda"):
        chain, _ = load_robot(robot)
        for budget in BUDGETS:
            cfg = SearchConfig(timeout=budget, restarts=100000, max_iterations=10_000_000)
            solver = BlindSearchSolver(chain, cfg)
            solver.solve(T, chain.mid)  # compile or load the kernels
            over, attempt, wall, name = [], [], [], f"budget {robot} {budget:g} s"
            for _ in range(repeats):
                t0 = time.perf_counter()
                r = solver.solve(T, chain.mid)
                wall.append(time.perf_counter() - t0)
                if "time budget spent" not in r.reason:
                    report.fail(name, f"not ended by its budget: {r.reason}")
                    break
                over.append(r.solve_time - budget)
                attempt.append(r.solve_time / (r.restarts + 1))
            else:  # the mark is per solve: its overshoot against its own attempts' time
                in_attempts = [o / a for o, a in zip(over, attempt)]
                report.line(name, [x / RESTART_CHUNK for x in in_attempts], 1.0,
                            unit="checks",
                            what=f"  (overshoot median {1e3 * statistics.median(over):.2f} ms"
                                 f" = {statistics.median(in_attempts):.2f} attempts, max "
                                 f"{1e3 * max(over):.2f} ms = {max(in_attempts):.2f} attempts;"
                                 f" one attempt median {1e3 * statistics.median(attempt):.2f}"
                                 f" ms; solve() wall max {max(wall):.3f} s)")


def mark_answers(ros, repeats: int, report: Report) -> None:
    from blind_search_ik.core.kinematics import make_transform
    from blind_search_ik.core.robots import TOOL_DOWN
    from test_ros_service import GOOD, SLOW, SLOW_PARAMS

    rig, made = suite_rig(ros)
    asked, got, still = [], [], True
    try:
        r = rig(threaded=True, timeout=2.0, **SLOW_PARAMS)
        assert r.ik_client is not None, "blind_search_ik_interfaces does not import"
        assert r.params.wait_for_services(timeout_sec=10.0)
        r.ask(make_transform(TOOL_DOWN, GOOD))  # warm up the service's solver
        for _ in range(repeats):
            n = len(r.results)
            r.send(make_transform(TOOL_DOWN, SLOW))
            assert r.spin_until(lambda: r.node.ik._solving is not None), "no topic solve"
            t0 = time.perf_counter()
            r.ask(make_transform(TOOL_DOWN, [0.4, -0.1, 0.3]))
            asked.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            future = r.params.get_parameters(["timeout"])
            assert r.spin_until(future.done), "get_parameters did not answer"
            got.append(time.perf_counter() - t0)
            still = still and r.node.ik._solving is not None and len(r.results) == n
            assert r.spin_until(lambda: len(r.results) == n + 1), "the topic solve did not end"
    except AssertionError as exc:
        report.fail("answers", f"not measured: {exc}")
        return
    finally:
        close_rigs(made)
    what = "" if still else "  (the topic solve had ended before the answers: not measured)"
    report.line("answers compute_ik during a 2 s topic solve", asked if still else [],
                ANSWER_MARK, what=what)
    report.line("answers get_parameters during a 2 s topic solve", got if still else [],
                ANSWER_MARK, what=what)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="Marks: " + ", ".join(MARKS) + ".")
    parser.add_argument("--repeats", type=int, default=3,
                        help="measurements per figure (default 3)")
    parser.add_argument("--marks", nargs="+", choices=MARKS, default=list(MARKS),
                        help="which marks to measure (default: all)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    start = datetime.datetime.now(datetime.timezone.utc)
    print(f"# timing marks: {', '.join(args.marks)}; {args.repeats} repeats each")
    print(f"# where: {socket.gethostname()}, {os.cpu_count()} CPUs, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"# when: {start.isoformat(timespec='seconds')} (UTC)", flush=True)
    report = Report()
    ros = None
    try:
        if "budget" in args.marks:
            mark_budget(args.repeats, report)
        if {"refusal", "exit", "answers"} & set(args.marks):
            from blind_search_ik.testing.harness import RosHarness, domain_id_for

            ros = RosHarness(domain_id_for(f"timing_marks_{os.getpid()}"))
        if "answers" in args.marks:
            mark_answers(ros, args.repeats, report)
        if "refusal" in args.marks:
            mark_refusal(ros, args.repeats, report)
        if "exit" in args.marks:
            mark_exit(ros, args.repeats, report)
    finally:
        if ros is not None:
            ros.close()
    took = (datetime.datetime.now(datetime.timezone.utc) - start).total_seconds()
    print(f"# done in {took:.0f} s; load average at end "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"# {'all marks met' if not report.missed else 'missed: ' + ', '.join(report.missed)}")
    return 1 if report.missed else 0


if __name__ == "__main__":
    sys.exit(main())
