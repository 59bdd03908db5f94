"""Numbers and lists as users type them: the value types of the CLI's options.

Every type refuses what makes no sense with a message that the parser turns into one line naming the
option ("gbds: error: --samples must be a whole number >= 1, got 1.5", :mod:`gbds.cli.main`).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from decimal import Decimal, InvalidOperation
from typing import TypeVar

__all__ = ["MAX_WHOLE", "counts", "floats", "names", "number", "whole"]

#: Whole numbers above this are refused (no count of gbds comes near it; int(Decimal("1e999999999"))
#: would not finish).
MAX_WHOLE = 10**18

T = TypeVar("T")


def _whole_number(text: str) -> int | None:
    """``text`` as a whole number if it is one (``100000``, ``1e5``, ``1_000``), else None."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = Decimal(text.strip().replace("_", ""))
    except InvalidOperation:
        return None
    if not value.is_finite() or value.adjusted() > 18 or value != value.to_integral_value():
        return None
    return int(value)


def whole(minimum: int = 1, maximum: int = MAX_WHOLE) -> Callable[[str], int]:
    """The type of a count option: a whole number as typed (``1e5`` or ``100000``) within bounds.

    Args:
        minimum: the smallest value that makes sense (1 for counts, 0 for seeds).
        maximum: the largest.

    Returns:
        The converter, which raises ``argparse.ArgumentTypeError`` for anything else.
    """
    bounds = f">= {minimum}" if maximum == MAX_WHOLE else f"from {minimum} to {maximum}"

    def convert(text: str) -> int:
        value = _whole_number(text)
        if value is None or not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(f"must be a whole number {bounds}, got {text}")
        return value

    convert.__name__ = "whole number"
    return convert


def _finite(text: str) -> float | None:
    """``text`` as a finite number if it is one, else None (``nan`` and ``inf`` mean nothing here)."""
    try:
        value = float(text)
    except ValueError:
        return None
    return value if math.isfinite(value) else None


def _listed(text: str, parse: Callable[[str], T | None], what: str) -> list[T]:
    """The comma-separated items of ``text``, each parsed (None: not one), empty items dropped."""
    values = [parse(v) for v in text.split(",") if v.strip()]
    if not values or any(v is None for v in values):
        raise argparse.ArgumentTypeError(f"must be comma-separated {what}, got {text}")
    return [v for v in values if v is not None]


def counts(text: str) -> list[int]:
    """The type of a list of sample counts (``--keep 1e4,60000``): whole numbers >= 1.

    Args:
        text: what the user typed.

    Returns:
        The counts.
    """

    def count(item: str) -> int | None:
        value = _whole_number(item)
        return value if value is not None and 1 <= value <= MAX_WHOLE else None

    return _listed(text, count, "whole numbers >= 1")


def number(positive: bool = False) -> Callable[[str], float]:
    """The type of a number option: finite (``nan`` and ``inf`` mean nothing for a parameter).

    Args:
        positive: refuse 0 and negative values too (lengths such as an alpha radius or a cell edge).

    Returns:
        The converter, which raises ``argparse.ArgumentTypeError`` for anything else.
    """

    def convert(text: str) -> float:
        value = _finite(text)
        if value is None or (positive and value <= 0):
            raise argparse.ArgumentTypeError(
                f"must be a number > 0, got {text}" if positive else f"must be a finite number, got {text}"
            )
        return value

    convert.__name__ = "number"
    return convert


def floats(text: str) -> list[float]:
    """The type of a vector option: comma-separated finite numbers (``-1.5,1.5,-1.5,1.5``).

    Args:
        text: what the user typed.

    Returns:
        The numbers.
    """
    return _listed(text, _finite, "finite numbers")


def names(text: str) -> list[str]:
    """The type of a list of names (``grid45,front1``).

    Args:
        text: what the user typed.

    Returns:
        The names, stripped, empty ones dropped.
    """
    return _listed(text, str.strip, "names")
