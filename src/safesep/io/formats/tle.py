"""The carrier from a two-line element set (TLE): checked up front, propagated with SGP4 to the
mission epoch and converted from TEME to GCRS.

A TLE is checked column by column before SGP4 sees it (NORAD's fixed format; Vallado,
Crawford, Hujsak, Kelso, "Revisiting Spacetrack Report #3", AIAA 2006-6753, Appendix A):
two lines of 69 characters, line numbers 1 and 2 in column 1, blanks where the format has
them, each field a number in its columns, the checksum of each line in column 69, the same
satellite number on both lines, an epoch that is a date, and elements in their ranges. The
first fault is a :class:`TleError` of one line naming the line and the column.

The state comes from the ``sgp4`` package (Vallado's SGP4, WGS-72, the TLE's epoch taken as
UTC) at the mission epoch, and skyfield's TEME -> GCRS rotation
(:meth:`skyfield.sgp4lib.EarthSatellite.at`, IAU 2000A nutation, its built-in time scale: no
download). An SGP4 error code (decay, eccentricity out of range) is a :class:`TleError` of one
line. SGP4 is a model for days: an epoch more than :data:`MAX_TLE_AGE_DAYS` from the element
set's is refused.

>>> lines = ("1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753",
...          "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667")
>>> tle_elements(lines).satnum, tle_elements(lines).epoch_utc
(5, '2000-06-27T18:50:19.733568')
"""

from __future__ import annotations

import datetime as dt
import functools
import hashlib
import re
from dataclasses import dataclass

import numpy as np
from sgp4 import __version__ as SGP4_VERSION
from sgp4.api import SGP4_ERRORS, Satrec
from skyfield import VERSION as _SKYFIELD_VERSION
from skyfield.api import EarthSatellite, load

from ...errors import InputError, read_user_file
from ...physics.timescales import tai_s_to_utc_iso, utc_iso_to_tai_s

SKYFIELD_VERSION = ".".join(str(x) for x in _SKYFIELD_VERSION)

__all__ = ["TleError", "ElementSet", "tle_elements", "check_tle", "checksum", "read_tle_file", "gcrs_state",
           "model_text", "MAX_TLE_AGE_DAYS"]

#: The largest distance [days] between the mission epoch and the element set's epoch that is
#: accepted. SGP4's error against precise ephemerides is of the order of a kilometre at the
#: element set's epoch and grows by kilometres a day in LEO (Kelso, "Validation of SGP4 and
#: IS-GPS-200D against GPS precision ephemerides", AAS 07-127, 2007): a month of it is tens of
#: kilometres, a few tenths of a degree of argument of latitude; beyond that the element set
#: says little about the orbit. Our choice, not a published limit.
MAX_TLE_AGE_DAYS = 30.0

_DAY_S = 86400.0

#: Line 1's fields: (first column, last column, name, kind); columns 1-based as in the format.
_LINE1 = ((3, 7, "satellite number", "satnum"), (8, 8, "classification", "class"),
          (19, 20, "epoch year", "year"), (21, 32, "epoch day of the year", "float"),
          (34, 43, "first derivative of the mean motion", "float"),
          (45, 52, "second derivative of the mean motion", "exp"), (54, 61, "BSTAR drag term", "exp"),
          (63, 63, "ephemeris type", "int"), (65, 68, "element set number", "int"))
_LINE2 = ((3, 7, "satellite number", "satnum"), (9, 16, "inclination", "float"),
          (18, 25, "right ascension of the ascending node", "float"), (27, 33, "eccentricity", "digits"),
          (35, 42, "argument of perigee", "float"), (44, 51, "mean anomaly", "float"),
          (53, 63, "mean motion", "float"), (64, 68, "revolution number at epoch", "int"))
_BLANKS = {1: (2, 9, 18, 33, 44, 53, 62, 64), 2: (2, 8, 17, 26, 34, 43, 52)}
_KINDS = {"satnum": re.compile(r"[0-9 ]{4}[0-9]|[A-HJ-NP-Z][0-9]{4}"), "class": re.compile(r"[UCS ]"),
          "int": re.compile(r" *[0-9]+| *"), "year": re.compile(r"[0-9]{2}"),
          "float": re.compile(r" *[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+) *"),
          "exp": re.compile(r"[-+ ][0-9]{5}[-+ ][0-9]"), "digits": re.compile(r"[0-9]{7}")}
_WHAT = {"satnum": "five digits (or Alpha-5: a letter and four digits)", "class": "U, C or S",
         "int": "a whole number", "year": "two digits", "float": "a decimal number", "exp": "a number in the TLE's exponent form "
         "(e.g. ' 28098-4' for 0.28098e-4)", "digits": "seven digits (a decimal point is implied before them)"}
#: Ranges of line 2's elements [deg, -, rev/day]: (columns, name, low, high, unit). 17 rev/day is
#: about an orbit at the Earth's surface (period 84.7 min).
_RANGES = (((9, 16), "inclination", 0.0, 180.0, "deg"), ((18, 25), "right ascension of the ascending node", 0.0,
           360.0, "deg"), ((35, 42), "argument of perigee", 0.0, 360.0, "deg"),
           ((44, 51), "mean anomaly", 0.0, 360.0, "deg"), ((53, 63), "mean motion", 0.0, 17.0, "rev/day"))


class TleError(InputError):
    """A malformed or unusable TLE or OMM; the message is one line naming where (line and column,
    or keyword) and what was expected."""

    def __init__(self, message, field="carrier_tle"):
        Exception.__init__(self, message)
        self.field = field


@dataclass(frozen=True)
class ElementSet:
    """An SGP4 element set, checked: its ``Satrec``, epoch (UTC text), the object's name and
    international designator (``None`` where the source has none), and what it came from (for the
    notes: ``kind`` "TLE" or "OMM", a description and the SHA-256 of the file, or of a TLE's two lines))."""

    satrec: Satrec
    epoch_utc: str
    name: str | None
    object_id: str | None
    kind: str
    source: str
    sha256: str

    @property
    def satnum(self):
        return self.satrec.satnum

    @property
    def epoch_tai_s(self):
        return utc_iso_to_tai_s(self.epoch_utc)


def checksum(line):
    """The TLE checksum of ``line``: the digits of columns 1-68 summed, each '-' counting 1, modulo 10.

    >>> checksum("1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4753")
    3
    """
    return sum(int(c) if c.isdigit() else c == "-" for c in line[:68]) % 10


def _where(source, n, first, last=None):
    cols = f"column {first}" if last is None or last == first else f"columns {first}-{last}"
    return f"{source} line {n} {cols}"


def _check_line(line, n, source):
    if not isinstance(line, str):
        raise TleError(f"{source} line {n}: {line!r} is not text (a TLE is two lines of 69 characters)")
    if len(line) != 69:
        raise TleError(f"{source} line {n}: {len(line)} characters, expected 69 (a TLE line holds columns 1-69)")
    if not line.isascii() or not line.isprintable():
        col = next(i for i, c in enumerate(line) if not (c.isascii() and c.isprintable())) + 1
        raise TleError(f"{_where(source, n, col)}: {line[col - 1]!r} is not a printable ASCII character")
    if line[0] != str(n):
        raise TleError(f"{_where(source, n, 1)}: line number {line[0]!r}, expected '{n}'")
    for col in _BLANKS[n]:
        if line[col - 1] != " ":
            raise TleError(f"{_where(source, n, col)}: {line[col - 1]!r}, expected a blank (the TLE's fixed columns)")
    for first, last, name, kind in (_LINE1 if n == 1 else _LINE2):
        text = line[first - 1:last]
        if not _KINDS[kind].fullmatch(text):
            raise TleError(f"{_where(source, n, first, last)} ({name}): {text!r}, expected {_WHAT[kind]}")
    if not line[68].isdigit():
        raise TleError(f"{_where(source, n, 69)} (checksum): {line[68]!r}, expected a digit")
    if int(line[68]) != checksum(line):
        raise TleError(f"{_where(source, n, 69)}: checksum {line[68]}, expected {checksum(line)} (the digits of "
                       "columns 1-68 summed, each '-' counting 1, modulo 10)")


def _epoch_utc(line1, source):
    """The epoch of line 1 as ISO UTC text (two-digit years 57-99 are 19xx, 00-56 20xx)."""
    yy, day = int(line1[18:20]), float(line1[20:32])
    year = 1900 + yy if yy >= 57 else 2000 + yy
    days_in_year = 366 if (year % 4 == 0 and year % 100 != 0) or year % 400 == 0 else 365
    if not 1.0 <= day < days_in_year + 1.0:
        raise TleError(f"{_where(source, 1, 21, 32)} (epoch day of the year): {line1[20:32].strip()}, expected a "
                       f"day in [1, {days_in_year + 1}) of {year}")
    t = dt.datetime(year, 1, 1) + dt.timedelta(microseconds=round((day - 1.0) * _DAY_S * 1e6))
    text = t.strftime("%Y-%m-%dT%H:%M:%S.%f")
    try:
        utc_iso_to_tai_s(text)
    except InputError as exc:  # outside the leap-second table
        raise TleError(f"{_where(source, 1, 19, 32)} (epoch): {text[:23]} UTC, expected an epoch {exc.allowed}") from None
    return text


def check_tle(line1, line2, source="carrier_tle"):
    """The epoch (UTC text) of the TLE ``line1``, ``line2``, after its checks (see the module's text);
    a :class:`TleError` naming the line and column of the first fault.

    >>> check_tle("1 00005U 58002B   00179.78495062  .00000023  00000-0  28098-4 0  4754",
    ...           "2 00005  34.2682 348.7242 1859667 331.7664  19.3264 10.82419157413667")
    Traceback (most recent call last):
    ...
    safesep.io.formats.tle.TleError: carrier_tle line 1 column 69: checksum 4, expected 3 (the digits of columns 1-68 summed, each '-' counting 1, modulo 10)
    """
    _check_line(line1, 1, source)
    _check_line(line2, 2, source)
    if line1[2:7] != line2[2:7]:
        raise TleError(f"{_where(source, 2, 3, 7)}: satellite number {line2[2:7].strip()!r}, expected "
                       f"{line1[2:7].strip()!r} as on line 1")
    for (first, last), name, low, high, unit in _RANGES:
        value = float(line2[first - 1:last])
        if not (low <= value <= high) or (name == "mean motion" and value == 0.0):
            bounds = f"(0, {high:g}]" if name == "mean motion" else f"[{low:g}, {high:g}]"
            raise TleError(f"{_where(source, 2, first, last)} ({name}): {value:g} {unit}, expected a value in "
                           f"{bounds} {unit}")
    return _epoch_utc(line1, source)


def _designator(text):
    """The international designator of columns 10-17 ('98067A  ') as COSPAR text ('1998-067A'), or None."""
    text = text.strip()
    m = re.fullmatch(r"([0-9]{2})([0-9]{3})([A-Z]{1,3})", text)
    if not m:
        return None
    yy = int(m.group(1))
    return f"{1900 + yy if yy >= 57 else 2000 + yy}-{m.group(2)}{m.group(3)}"


def tle_elements(lines, source="carrier_tle", name=None) -> ElementSet:
    """The checked :class:`ElementSet` of a TLE, ``lines = [line1, line2]`` (:func:`check_tle`), of the
    object ``name`` (None: unnamed).

    Trailing blanks and line ends are removed first (copied text often has them)."""
    if isinstance(lines, str) or len(lines) != 2:
        raise TleError(f"{source}: {len(lines) if not isinstance(lines, str) else 1} lines, expected two "
                       "(carrier_tle = [line1, line2])")
    line1, line2 = (x.rstrip() if isinstance(x, str) else x for x in lines)
    epoch = check_tle(line1, line2, source)
    sat = Satrec.twoline2rv(line1, line2)
    digest = hashlib.sha256(f"{line1}\n{line2}\n".encode("ascii")).hexdigest()
    return ElementSet(sat, epoch, name, _designator(line1[9:17]), "TLE", f"TLE of satellite {line1[2:7].strip()}",
                      f"{digest} (of its two lines)")


def read_tle_file(path):
    """``([line1, line2], name)`` of a TLE file: two lines, or three with a title line first (its
    name, without a leading '0 '; None for two lines); blank lines are skipped."""
    text = read_user_file(path, "TLE", TleError)
    lines = [x.rstrip() for x in text.split("\n") if x.strip()]
    if len(lines) == 3 and not lines[0].startswith("1 "):
        return lines[1:], lines[0].removeprefix("0 ").strip()[:24] or None
    if len(lines) != 2:
        raise TleError(f"{path}: {len(lines)} lines, expected a TLE: two lines (or three, a title line first)",
                       "--carrier-tle")
    return lines, None


def gcrs_state(elements: ElementSet, epoch_tai_s: float, field="epoch"):
    """``(r_m (3,), v_m_s (3,))``: SGP4's state of ``elements`` at ``epoch_tai_s`` (seconds of TAI since
    2000-01-01 TAI), rotated from TEME to GCRS by skyfield. A :class:`TleError` if the epoch is more
    than :data:`MAX_TLE_AGE_DAYS` from the element set's, or if SGP4 returns an error code."""
    age_days = (epoch_tai_s - elements.epoch_tai_s) / _DAY_S
    where = f"{field} = {tai_s_to_utc_iso(epoch_tai_s, 3)} UTC"
    if not abs(age_days) <= MAX_TLE_AGE_DAYS:
        raise TleError(f"{where}: must be within {MAX_TLE_AGE_DAYS:g} days of the carrier {elements.kind}'s epoch "
                       f"{elements.epoch_utc[:23]} UTC (SGP4 is a model for days), it is {abs(age_days):.4g} days "
                       f"{'after' if age_days > 0 else 'before'}", field)
    ts = _timescale()
    t = ts.tai(2000, 1, 1, 0, 0, epoch_tai_s)
    at = EarthSatellite.from_satrec(elements.satrec, ts).at(t)
    code = int(elements.satrec.error)
    if code != 0:
        raise TleError(f"{where}: SGP4 cannot propagate the carrier {elements.kind} there, {age_days:+.4g} days "
                       f"from its epoch: error {code}, {SGP4_ERRORS.get(code, 'unknown')}", field)
    r, v = np.asarray(at.position.m, dtype=float), np.asarray(at.velocity.m_per_s, dtype=float)
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(v))):
        raise TleError(f"{where}: SGP4's state of the carrier {elements.kind} there is not finite", field)
    return r, v


def model_text():
    """How the state was made, for the notes: ``(propagation, frames)``."""
    return f"SGP4 (sgp4 {SGP4_VERSION}, WGS-72)", f"TEME -> GCRS by skyfield {SKYFIELD_VERSION} (IAU 2000A)"


@functools.lru_cache(maxsize=1)
def _timescale():
    """skyfield's time scale from its built-in leap-second and Delta T tables (no download)."""
    return load.timescale(builtin=True)

