"""Per-sample status codes of batched computations (like sgp4's error codes).

A batched function never raises on one bad sample: it returns NaN for that sample's
results and one of these codes in its ``status`` array.

>>> int(OK), int(NO_CROSSING)
(0, 2)
"""

import numpy as np

__all__ = ["OK", "DEGENERATE", "NO_CROSSING", "NON_FINITE", "describe"]

#: Result is valid.
OK = np.uint8(0)
#: A geometric quantity is undefined (for example Eq. (26) with δe = δi = 0).
DEGENERATE = np.uint8(1)
#: No crossing of the T-N plane between separation and the second maneuver.
NO_CROSSING = np.uint8(2)
#: An input of this sample was not finite.
NON_FINITE = np.uint8(3)

_TEXT = {
    0: "ok",
    1: "degenerate geometry",
    2: "no crossing of the T-N plane before the second maneuver",
    3: "non-finite input",
}


def describe(code):
    """Text of a status code.

    >>> describe(NO_CROSSING)
    'no crossing of the T-N plane before the second maneuver'
    """
    return _TEXT[int(code)]
