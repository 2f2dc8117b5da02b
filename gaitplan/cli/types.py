"""argparse types: each rejects a bad value with a message naming it, before any work."""

from __future__ import annotations

import argparse
import math


def number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = number(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def non_negative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = number(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def fraction(text: str) -> float:
    """argparse type: a number in [0, 1)."""
    value = number(text)
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be in [0, 1)")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


def open_interval_fraction(text: str) -> float:
    """argparse type: a number in (0, 1)."""
    value = number(text)
    if not 0.0 < value < 1.0:
        raise argparse.ArgumentTypeError(f"{text!r} must be in (0, 1)")
    return value


#: Most speeds one list may hold (each is one optimisation).
MAX_SPEEDS = 1000


def speed_list(text: str) -> list[float]:
    """argparse type: speeds [m/s] as "0.4", "0.2,0.4,1.0" or a range "START:STOP:STEP".

    Every speed must be finite and > 0, and a list holds at most :data:`MAX_SPEEDS`.
    """
    usage = f"{text!r} is not a speed list (e.g. 0.4 or 0.2,0.4 or 0.1:2.0:0.1)"
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
        else:
            values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(usage) from None
    if ":" in text:
        if not all(math.isfinite(v) for v in (start, stop, step)):
            raise argparse.ArgumentTypeError(f"{text!r}: START, STOP and STEP must be finite")
        if step <= 0 or stop < start:
            raise argparse.ArgumentTypeError(f"{usage}: STEP must be > 0 and STOP >= START")
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > MAX_SPEEDS:
            raise argparse.ArgumentTypeError(
                f"{text!r} gives {count} speeds; at most {MAX_SPEEDS} (use a larger STEP)"
            )
        values = [round(start + i * step, 10) for i in range(count)]
    if len(values) > MAX_SPEEDS:
        raise argparse.ArgumentTypeError(
            f"{text!r} gives {len(values)} speeds; at most {MAX_SPEEDS}"
        )
    if not values or any(not math.isfinite(v) or v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: every speed must be finite and > 0")
    return values


def npz_path(text: str) -> str:
    """argparse type: an output file name ending in .npz (the format ``--save`` writes)."""
    if not text.lower().endswith(".npz"):
        raise argparse.ArgumentTypeError(
            f"{text!r}: --save writes a NumPy .npz archive; give a name ending in .npz "
            "(use --csv for CSV)"
        )
    return text
