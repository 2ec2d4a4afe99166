"""What the CCSDS messages read in KVN share (CCSDS 502.0-B-3 OPM and 508.0-B-1 CDM, section
"KVN"): the ``KEYWORD = value [unit]`` line, the keyword's item with its line number, and the
checked number of an item, so that the OPM and the CDM readers (:mod:`.opm`, :mod:`.cdm`) parse
and report a value the same way."""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["KVN_LINE", "Item", "short", "float_of"]

#: A KVN line: keyword, value, optional [unit].
KVN_LINE = re.compile(r"^\s*([A-Z0-9_]+)\s*=\s*(.*?)\s*(?:\[([^\]]*)\])?\s*$")


@dataclass
class Item:
    """A keyword's value as written, its unit (None: none written) and its line."""

    line: int
    value: str
    unit: str | None = None


def short(text, limit=40):
    """``text`` quoted for a one-line error, cut to ``limit`` characters.

    >>> short("x" * 50)
    "'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...'"
    """
    return repr(text if len(text) <= limit else text[:limit - 3] + "...")


def float_of(item: Item, key, source, error, unit=None):
    """The float of ``item``'s value, or ``error`` (an exception class) with one line naming
    ``source``, the line, ``key`` and the ``unit`` expected."""
    try:
        return float(item.value)
    except ValueError:
        raise error(f"{source}: line {item.line}: {key} = {short(item.value)}, expected a number"
                    + (f" in [{unit}]" if unit else "")) from None
