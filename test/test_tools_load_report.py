"""``blind-search-ik load``'s figures and pass marks, without running the load: the CDR reading
of an IkResult, the 10 s windows, and that each pass mark fails when its figure is off."""

import copy
import math

import pytest

from blind_search_ik.tools.load_report import _windows, pass_marks
from blind_search_ik.tools.load_roles import result_fields
from core_helpers import require_interfaces

GOOD = {
    "node_alive_at_end": True, "node_exit_code": 0, "node_stderr_tracebacks": 0,
    "rss_kib_start": 270_000, "rss_kib_end": 275_000,
    "target_latency_ms": {"p50": 3.0, "p99": 14.0, "max": 40.0},
    "call_latency_ms": {"p50": 5.0, "p99": 19.9, "max": 60.0},
    "target_answers_per_window": [9000, 9100], "call_answers_per_window": [900, 950],
    "parameter_changes": 20, "parameter_changes_accepted": 20,
    "kills": [(1117, 123456789)],
}


def test_all_marks_pass_on_good_figures():
    """Figures within every mark give no failure."""
    assert pass_marks(copy.deepcopy(GOOD)) == []


@pytest.mark.parametrize("change, words", [
    ({"node_alive_at_end": False}, "crash"),
    ({"node_exit_code": -6}, "crash"),
    ({"node_stderr_tracebacks": 1}, "crash"),
    ({"rss_kib_end": 297_001}, "RSS"),  # +10.0004 %
    ({"rss_kib_end": 242_999}, "RSS"),  # a drop counts too
    ({"target_latency_ms": {"p50": 3.0, "p99": 20.0, "max": 40.0}}, "target_latency_ms p99"),
    ({"call_latency_ms": {"p50": 3.0, "p99": math.nan, "max": 40.0}}, "call_latency_ms p99"),
    ({"target_answers_per_window": [9000, 0]}, "target_answers_per_window"),
    ({"call_answers_per_window": []}, "call_answers_per_window"),
    ({"parameter_changes_accepted": 19}, "parameter changes"),
    ({"kills": [None]}, "in flight"),
], ids=["dead", "exit-code", "traceback", "rss-up", "rss-down", "target-p99", "call-p99-nan",
        "empty-window", "no-window", "parameter", "kill"])
def test_each_mark_fails_on_its_figure(change, words):
    """Each pass mark, and only it, fails when its own figure is past the mark (20 ms is not
    below 20 ms; NaN, no answers at all, is not either)."""
    figures = dict(copy.deepcopy(GOOD), **change)
    failed = pass_marks(figures)
    assert len(failed) == 1 and words in failed[0], failed


def test_windows_count_whole_windows_and_a_last_half():
    """Answers per 10 s window from the start; a last part of at least 5 s is a window too
    (whole: answers to the last requests land just after the end); later ones are not
    counted."""
    s = 1_000_000_000
    times = [0, 1 * s, 12 * s, 26 * s, 31 * s]
    assert _windows(times, 0, 25 * s) == [2, 1, 1]  # 25 s: two whole windows and a half
    assert _windows(times, 0, 24 * s) == [2, 1]
    assert _windows(times, 0, 40 * s) == [2, 1, 1, 1]


def test_result_fields_reads_stamp_and_code_of_a_serialized_ik_result():
    """The stamp and code read from the CDR bytes are those of the message, for frame_ids of
    every length modulo 4 (the padding before error_code)."""
    require_interfaces()
    from rclpy.serialization import serialize_message

    from blind_search_ik.ros.service import load_interfaces

    result_type, _ = load_interfaces()
    for frame in ("", "a", "ab", "abc", "base_link"):
        msg = result_type()
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1_797_000_000, 123_456_789
        msg.header.frame_id = frame
        msg.error_code = -7
        msg.message = "superseded"
        assert result_fields(serialize_message(msg)) == (1_797_000_000_123_456_789, -7)
