"""Numbers in messages: plain text, never a NumPy repr such as ``np.float64(-1.5)``."""

from __future__ import annotations

import math
from typing import Any


def fmt_number(value: Any, digits: int = 6) -> str:
    """``value`` as short plain text: ``-1.5``, ``81.91``, ``nan``, ``inf``, ``360``.

    Integers (Python or NumPy) print in full; other numbers with ``digits`` significant digits
    (``:g`` style). Anything that is not a number prints as its ``repr`` cut to 40 characters,
    so a hostile value cannot blow up a message.

    Parameters
    ----------
    value : Any
        The value to print.
    digits : int, default=6
        Significant digits of a number that is not an integer.
    """
    if isinstance(value, bool):
        return str(value)
    try:
        if int(value) == value and not isinstance(value, float | complex) and abs(value) < 1e18:
            return str(int(value))
    except (TypeError, ValueError, OverflowError):
        pass
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        text = repr(value)
        return text if len(text) <= 40 else text[:37] + "..."
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"
