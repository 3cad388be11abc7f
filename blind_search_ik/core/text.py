"""Names from outside (frame ids, joint and link names) in reasons and log lines, cut short.

A 1 MB frame_id or a message with 100,000 joint names must not be written
whole into a log line or a diagnostics value: names are cut to ``NAME_LIMIT``
characters and lists to ``LIST_LIMIT`` items, with the full size noted.
"""

from __future__ import annotations

NAME_LIMIT, LIST_LIMIT = 80, 12


def cut(text) -> str:
    """A name cut to ``NAME_LIMIT`` characters, with its full length noted, if longer."""
    text = str(text)
    return text if len(text) <= NAME_LIMIT else f"{text[:NAME_LIMIT]}... ({len(text)} characters)"


def short(text) -> str:
    """``repr`` of a name, cut to ``NAME_LIMIT`` characters (with its full length) if longer."""
    text = str(text)
    if len(text) <= NAME_LIMIT:
        return repr(text)
    return f"{text[:NAME_LIMIT]!r}... ({len(text)} characters)"


def short_list(names) -> str:
    """``[a, b, ...]`` of cut names, at most ``LIST_LIMIT`` of them (with the count if more)."""
    names = list(names)
    shown = ", ".join(short(n) for n in names[:LIST_LIMIT])
    more = f", ... ({len(names)} in all)" if len(names) > LIST_LIMIT else ""
    return f"[{shown}{more}]"
