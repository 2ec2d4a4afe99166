"""The NRLMSIS inputs of a mission (issue 26): the solar and geomagnetic indices read from a
space-weather file the user supplies (CelesTrak's ``SW-All.csv`` format, read locally, never
downloaded), and the mission's ``[drag] model = "nrlmsis"`` resolved to the orbit-averaged
density that the linear model takes (:func:`resolve_atmosphere`, called once per mission by
:func:`safesep.io.invocation.command_mission`).

The indices of a day follow pymsis' own reader (``pymsis.utils.get_f107_ap``, tests compare):
F10.7 is the observed flux of the PREVIOUS day (``F10.7_OBS``), F10.7a the observed 81-day mean
centred on the day (``F10.7_OBS_CENTER81``), Ap the day's mean (``AP_AVG``).

>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "sw.csv"
>>> _ = p.write_text("DATE,AP_AVG,F10.7_OBS,F10.7_OBS_CENTER81\\n2026-01-01,5,140.0,150.0\\n2026-01-02,7,160.0,151.0\\n")
>>> space_weather_indices(p, "2026-01-02T12:00:00")
(140.0, 151.0, 7.0)
>>> space_weather_indices(p, "2026-01-01T12:00:00")
Traceback (most recent call last):
...
safesep.errors.InputError: drag.space_weather_file = '...sw.csv': must be a file with rows for 2025-12-31 (F10.7 of the previous day) and 2026-01-01 (the mission epoch's day); the file covers 2026-01-01 to 2026-01-02
"""

from __future__ import annotations

import csv
import datetime as _dt
import io
from pathlib import Path

from ...errors import InputError, read_user_file

__all__ = ["space_weather_indices", "resolve_atmosphere", "SPACE_WEATHER_COLUMNS"]

#: The columns read: the day, its Ap, the observed F10.7 and its centred 81-day mean (CelesTrak SW-All.csv).
SPACE_WEATHER_COLUMNS = ("DATE", "AP_AVG", "F10.7_OBS", "F10.7_OBS_CENTER81")

_FIELD = "drag.space_weather_file"


class _FileError(InputError):
    def __init__(self, message):  # read_user_file's "<path>: no such space weather file", with the field
        Exception.__init__(self, f"{_FIELD}: {message}")
        self.field = _FIELD


#: The mission field each column gives (its bounds are the schema's).
_GIVES = {"F10.7_OBS": "f107_sfu", "F10.7_OBS_CENTER81": "f107a_sfu", "AP_AVG": "ap"}


def _number(path, row, day, column):
    """The value of ``column`` on ``day``, checked against the bounds of the mission field it gives."""
    from ...mission.fieldtext import bounds_text
    from ...mission.schema import field_info, unit_of

    text = (row.get(column) or "").strip()
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value >= 0.0:  # empty, not a number, or CelesTrak's negative fill value
        raise InputError(_FIELD, str(path), "-", f"a file giving {column} on {day} (it reads {text!r})")
    key = _GIVES[column]
    info = field_info(("drag", key))
    low, high = (next(getattr(m, a) for m in info.metadata if getattr(m, a, None) is not None) for a in ("ge", "le"))
    if not low <= value <= high:
        unit = unit_of(("drag", key))
        unit = "" if unit == "-" else f" {unit}"
        raise InputError(_FIELD, str(path), "-", f"a file whose {column} on {day} is {bounds_text(info)}{unit} (the range of "
                         f"drag.{key}); it reads {value:g}{unit}")
    return value


def space_weather_indices(path, utc_iso):
    """``(f107_sfu, f107a_sfu, ap)`` at the UTC day of ``utc_iso`` from the space-weather file
    ``path`` (see the module's text); a one-line :class:`InputError` naming the file, the day and
    the column when a row or a value is missing."""
    text = read_user_file(path, "space weather", _FileError)
    reader = csv.DictReader(io.StringIO(text))
    missing = [c for c in SPACE_WEATHER_COLUMNS if c not in (reader.fieldnames or ())]
    if missing:
        raise InputError(_FIELD, str(path), "-", "a CelesTrak space-weather CSV file (SW-All.csv) with the columns "
                         + ", ".join(SPACE_WEATHER_COLUMNS) + f" (missing {', '.join(missing)})")
    rows, lines = {}, {}
    for line, r in enumerate(reader, start=2):  # line 1: the header
        date = (r.get("DATE") or "").strip()
        if date in rows:
            raise InputError(_FIELD, str(path), "-", f"a file with one row per day ({date} is on lines {lines[date]} "
                             f"and {line})")
        rows[date], lines[date] = r, line
    day = _dt.date.fromisoformat(utc_iso[:10])
    before = day - _dt.timedelta(days=1)
    if day.isoformat() not in rows or before.isoformat() not in rows:
        dates = sorted(rows)
        covers = f"covers {dates[0]} to {dates[-1]}" if dates else "has no rows"
        raise InputError(_FIELD, str(path), "-", f"a file with rows for {before} (F10.7 of the previous day) and {day} "
                         f"(the mission epoch's day); the file {covers}")
    today = rows[day.isoformat()]
    return (_number(path, rows[before.isoformat()], before, "F10.7_OBS"),
            _number(path, today, day, "F10.7_OBS_CENTER81"), _number(path, today, day, "AP_AVG"))


def resolve_atmosphere(mission, mission_path=None):
    """``(mission, notes)``: a mission with ``[drag] model = "nrlmsis"`` with its indices from its
    ``space_weather_file`` (relative to the mission file's folder) if it names one, and with
    ``drag.density_kg_m3`` = the NRLMSIS 2.1 density averaged over one revolution of the carrier
    from the release (:func:`safesep.dynamics.atmosphere.orbit_averaged_density_kg_m3`; computed
    only when drag is on); any other mission unchanged, without notes."""
    d = mission.drag
    if d.model != "nrlmsis":
        return mission, ()
    # here: skyfield and pymsis only for missions that use NRLMSIS (a quick `design` otherwise)
    from ...dynamics.atmosphere import orbit_averaged_density_kg_m3

    notes = []
    if d.space_weather_file is not None:
        p = Path(d.space_weather_file)
        if not p.is_absolute() and mission_path is not None:
            p = Path(mission_path).parent / p
        f107, f107a, ap = space_weather_indices(p, mission.epoch)
        mission = mission.replace(drag={"f107_sfu": f107, "f107a_sfu": f107a, "ap": ap})
        notes.append(f"[drag] f107_sfu = {f107:g} sfu, f107a_sfu = {f107a:g} sfu, ap = {ap:g}: from {p} at the "
                     f"mission epoch's day ({mission.epoch[:10]})")
    if mission.drag.enabled:
        d = mission.drag
        rho = orbit_averaged_density_kg_m3(mission)
        mission = mission.replace(drag={"density_kg_m3": rho})
        notes.append(f"[drag] density_kg_m3 = {rho:.6g} kg/m^3: NRLMSIS 2.1 averaged over one revolution of the "
                     f"carrier from the release (F10.7 = {d.f107_sfu:g} sfu, F10.7a = {d.f107a_sfu:g} sfu, "
                     f"Ap = {d.ap:g})")
    return mission, tuple(notes)
