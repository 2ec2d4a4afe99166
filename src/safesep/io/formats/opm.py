"""Reading a CCSDS Orbit Parameter Message (OPM, CCSDS 502.0-B-3; versions 1.0 to 3.0), KVN or
XML, as other tools write them, into an :class:`safesep.io.formats.ccsds.OpmState`.

The reader is safesep's own (no ccsds-ndm needed): every line or element is checked before a
value is used, and the first fault is an :class:`safesep.io.formats.ccsds.OpmError` of one line naming
the file, the line and what was expected. What is read:

- the keywords of Tables 3-1 to 3-3 (header, metadata, state vector, osculating Keplerian
  elements, spacecraft parameters, covariance, maneuvers, ``USER_DEFINED_*``); any other keyword
  is refused, as is a keyword given twice outside a maneuver block;
- units as written in brackets (or an XML ``units`` attribute): any unit of the right dimension,
  ``[km]`` or ``[m]``, ``[km/s]``, ``[m/s]`` or ``[m×s⁻¹]``, ``[m**2]`` or ``[m²]``; without one the
  standard's unit (km, km/s, kg, m**2, s); values are stored in SI;
- ``CENTER_NAME = EARTH``; ``TIME_SYSTEM`` UTC, TAI, TT or GPS; ``REF_FRAME`` one of the frames of
  :mod:`safesep.io.formats.frames` (rotated there into the inertial frame by :func:`safesep.io.formats.carrier.carrier_from_opm`);
- maneuver blocks opened by ``MAN_EPOCH_IGNITION``, with ``MAN_REF_FRAME`` (RTN or an inertial or
  rotated frame) and ``MAN_DV_1..3`` (``MAN_DURATION`` 0 s and ``MAN_DELTA_MASS`` unknown when left
  out, as Orekit reads them): kept in the state, not used by a carrier;
- XML entities and DOCTYPE declarations are refused (:func:`xml_root`, shared with the OMM).

>>> import numpy as np
>>> from safesep.io.formats.ccsds import OpmState, opm_text
>>> s = OpmState("SAT", "UNKNOWN", 1e8, np.array([7e6, 0.0, 0.0]), np.array([0.0, 7.5e3, 0.0]))
>>> text = opm_text(s, originator="SAFESEP", creation_tai_s=1e8)
>>> read_opm_text(text.replace("7000.000000", "7000000.0 [m]"), "sat.opm").r_m.tolist()
[7000000.0, 0.0, 0.0]
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ...errors import InputError, read_user_file
from ...physics.timescales import TIME_SYSTEMS, iso_to_tai_s
from .ccsds import Maneuver, OpmError, OpmState
from .frames import INERTIAL_FRAMES, LOCAL_FRAMES, ROTATED_FRAMES, canonical_frame
from .kvn import KVN_LINE, Item, float_of, short

__all__ = ["read_opm", "read_opm_text", "xml_root", "OPM_KEYWORDS", "parse_unit"]

#: Keywords of an OPM by part (CCSDS 502.0-B-3 Tables 3-1 to 3-3); covariance terms CX_X.. and
#: USER_DEFINED_* are matched by pattern.
OPM_KEYWORDS = {
    "header": ("CCSDS_OPM_VERS", "CLASSIFICATION", "CREATION_DATE", "ORIGINATOR", "MESSAGE_ID"),
    "metadata": ("OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "REF_FRAME_EPOCH", "TIME_SYSTEM"),
    "state": ("EPOCH", "X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT"),
    "keplerian": ("SEMI_MAJOR_AXIS", "ECCENTRICITY", "INCLINATION", "RA_OF_ASC_NODE", "ARG_OF_PERICENTER",
                  "TRUE_ANOMALY", "MEAN_ANOMALY", "GM"),
    "spacecraft": ("MASS", "SOLAR_RAD_AREA", "SOLAR_RAD_COEFF", "DRAG_AREA", "DRAG_COEFF"),
    "covariance": ("COV_REF_FRAME",),
    "maneuver": ("MAN_EPOCH_IGNITION", "MAN_DURATION", "MAN_DELTA_MASS", "MAN_REF_FRAME", "MAN_DV_1", "MAN_DV_2",
                 "MAN_DV_3"),
}
_KNOWN = {k for keys in OPM_KEYWORDS.values() for k in keys}
_OTHER = re.compile(r"C[XYZ](?:_DOT)?_[XYZ](?:_DOT)?|USER_DEFINED(?:_[A-Za-z0-9_]+)?")
_MANDATORY = ("CCSDS_OPM_VERS", "CREATION_DATE", "ORIGINATOR", "OBJECT_NAME", "OBJECT_ID", "CENTER_NAME",
              "REF_FRAME", "TIME_SYSTEM", "EPOCH", "X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT")
_VERSIONS = ("1.0", "2.0", "3.0")

#: Dimensions as powers of the base units (m, s, kg, deg).
_LENGTH, _VELOCITY, _AREA, _MASS, _TIME = {"m": 1}, {"m": 1, "s": -1}, {"m": 2}, {"kg": 1}, {"s": 1}
_ANGLE, _GM = {"deg": 1}, {"m": 3, "s": -2}
#: keyword -> (dimension, its name, the standard's unit: the unit of a value written without one).
_QUANTITY = {**{k: (_LENGTH, "a length", "km") for k in ("X", "Y", "Z", "SEMI_MAJOR_AXIS")},
             **{k: (_VELOCITY, "a velocity", "km/s") for k in ("X_DOT", "Y_DOT", "Z_DOT", "MAN_DV_1", "MAN_DV_2",
                                                              "MAN_DV_3")},
             **{k: (_ANGLE, "an angle", "deg") for k in ("INCLINATION", "RA_OF_ASC_NODE", "ARG_OF_PERICENTER",
                                                        "TRUE_ANOMALY", "MEAN_ANOMALY")},
             "GM": (_GM, "a gravitational parameter", "km**3/s**2"), "MASS": (_MASS, "a mass", "kg"),
             "MAN_DELTA_MASS": (_MASS, "a mass", "kg"), "SOLAR_RAD_AREA": (_AREA, "an area", "m**2"),
             "DRAG_AREA": (_AREA, "an area", "m**2"), "MAN_DURATION": (_TIME, "a duration", "s"),
             "ECCENTRICITY": ({}, "a number", ""), "SOLAR_RAD_COEFF": ({}, "a number", ""),
             "DRAG_COEFF": ({}, "a number", "")}
#: Base units: name -> (factor to the SI base, base).
_UNITS = {"m": (1.0, "m"), "km": (1e3, "m"), "s": (1.0, "s"), "kg": (1.0, "kg"), "g": (1e-3, "kg"),
          "deg": (1.0, "deg")}
_SUPERSCRIPTS = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")


def parse_unit(text):
    """``(factor to SI, dimension)`` of a unit as OPMs write it, or None when it is not one.

    >>> parse_unit("km/s"), parse_unit("m×s⁻¹"), parse_unit("km**3/s**2")[1], parse_unit("furlong")
    ((1000.0, {'m': 1, 's': -1}), (1.0, {'m': 1, 's': -1}), {'m': 3, 's': -2}, None)
    """
    t = re.sub(r"([⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+)", lambda m: "^" + m.group(1).translate(_SUPERSCRIPTS),
               str(text).strip().replace(" ", "").replace("**", "^"))
    if not t:
        return None
    parts = t.split("/")
    if len(parts) > 2:
        return None
    factor, dims = 1.0, {}
    for sign, part in zip((1, -1), parts):
        for token in re.split(r"[×·*.]", part):
            m = re.fullmatch(r"([A-Za-z]+)(?:\^(-?[0-9]))?", token)  # powers -9..9: no unit has more
            if m is None or m.group(1).lower() not in _UNITS:
                return None
            scale, base = _UNITS[m.group(1).lower()]
            power = sign * int(m.group(2) or 1)
            factor *= scale ** power
            dims[base] = dims.get(base, 0) + power
    return factor, {k: v for k, v in dims.items() if v != 0}



@dataclass
class _Fields:
    """First occurrence of each keyword (with its line and unit); every keyword in order."""

    first: dict = field(default_factory=dict)
    all: list = field(default_factory=list)



def _one(exc):
    return " ".join(str(exc).split())[:120]


def _add(out, key, item, source):
    if not (key in _KNOWN or _OTHER.fullmatch(key)):
        raise OpmError(f"{source}: line {item.line}: unknown keyword {key} (CCSDS 502.0-B-3 OPM, Tables 3-1 to 3-3)")
    if key in out.first and key not in OPM_KEYWORDS["maneuver"] and key != "USER_DEFINED":
        raise OpmError(f"{source}: line {item.line}: keyword {key} given twice (first on line {out.first[key].line})")
    out.first.setdefault(key, item)
    out.all.append((key, item))




def _kvn_fields(text, source):
    out = _Fields()
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("COMMENT") or line in ("META_START", "META_STOP"):
            continue
        mt = KVN_LINE.match(line)
        if not mt:
            raise OpmError(f"{source}: line {n}: expected 'KEYWORD = value [unit]', got {short(line)}")
        _add(out, mt.group(1), Item(n, mt.group(2), mt.group(3)), source)
    return out


def xml_root(text, source, kind, error):
    """The lxml root element of an XML message, parsed without entities, network or DTD: a
    document with a DOCTYPE declaration or an entity reference is refused (``kind``: "OPM", "OMM";
    ``error``: the exception class of one message)."""
    from lxml import etree

    try:
        root = etree.fromstring(text.encode("utf-8"), etree.XMLParser(resolve_entities=False, no_network=True,
                                                                      load_dtd=False))
    except etree.XMLSyntaxError as exc:
        line = exc.position[0] if exc.position else "?"
        if "Entity" in str(exc.msg):  # a reference to an entity that no DTD declares
            raise error(f"{source}: line {line}: XML entities are refused in an {kind} ({_one(exc.msg)})") from None
        raise error(f"{source}: line {line}: not well-formed XML, expected a complete <{kind.lower()}> document "
                    f"({_one(exc.msg)})") from None
    dtd = root.getroottree().docinfo.internalDTD
    if dtd is not None or any(isinstance(el, etree._Entity) for el in root.iter()):
        line = next((el.sourceline for el in root.iter() if isinstance(el, etree._Entity)), 1)
        raise error(f"{source}: line {line}: XML entities (and DOCTYPE declarations) are refused in an {kind}; "
                    "write the values themselves")
    return root


def _xml_fields(text, source):
    from lxml import etree

    root = xml_root(text, source, "OPM", OpmError)
    if etree.QName(root).localname != "opm":
        raise OpmError(f"{source}: line {root.sourceline}: root element <{etree.QName(root).localname}>, "
                       "expected <opm>")
    out = _Fields()
    out.first["CCSDS_OPM_VERS"] = Item(root.sourceline, root.get("version", ""))
    for el in root.iter():
        if not isinstance(el.tag, str):
            continue
        name = etree.QName(el).localname
        if name.isupper() and len(el) == 0 and name != "COMMENT":
            _add(out, name, Item(el.sourceline, (el.text or "").strip(), el.get("units")), source)
    return out


def _number(key, item, source):
    """The value of ``item`` in SI (the unit written, or the standard's), after its checks."""
    dims, what, standard = _QUANTITY[key]
    unit = item.unit.strip() if item.unit is not None and item.unit.strip() else standard
    parsed = parse_unit(unit) if unit else (1.0, {})
    if parsed is None or parsed[1] != dims:
        expected = f"[{standard}] or another unit of it" if standard else "no unit"
        raise OpmError(f"{source}: line {item.line}: {key} in [{unit}], expected {what} ({expected})")
    return float_of(item, key, source, OpmError, unit) * parsed[0]


def _epoch(item, key, time_system, source):
    try:
        return iso_to_tai_s(item.value, time_system)
    except InputError as exc:
        raise OpmError(f"{source}: line {item.line}: {key} = {item.value}, expected an ISO 8601 epoch in "
                       f"{time_system} ({exc})") from None


def _check_metadata(f: _Fields, source):
    for key in _MANDATORY:
        if key not in f.first:
            unit = _QUANTITY.get(key, (None, None, ""))[2]
            raise OpmError(f"{source}: missing mandatory keyword {key}" + (
                f" (expected '{key} = <value> [{unit}]')" if unit else ""))
    version = f.first["CCSDS_OPM_VERS"]
    if version.value not in _VERSIONS:
        raise OpmError(f"{source}: line {version.line}: CCSDS_OPM_VERS = {version.value}, expected "
                       f"{', '.join(_VERSIONS)}")
    for key in ("OBJECT_NAME", "OBJECT_ID"):
        if not f.first[key].value:
            raise OpmError(f"{source}: line {f.first[key].line}: {key} is empty, expected the carrier's "
                           + ("name" if key == "OBJECT_NAME" else "identifier (e.g. its international designator "
                                                                  "1998-067A)"))
    center = f.first["CENTER_NAME"]
    if center.value.upper() != "EARTH":
        raise OpmError(f"{source}: line {center.line}: CENTER_NAME = {center.value}, expected EARTH (the carrier's "
                       "state about the Earth's centre)")
    frame = f.first["REF_FRAME"]
    if canonical_frame(frame.value) is None:
        raise OpmError(f"{source}: line {frame.line}: REF_FRAME = {frame.value}, expected a frame safesep can "
                       f"rotate into its inertial one ({', '.join(INERTIAL_FRAMES + ROTATED_FRAMES)}; ITRF "
                       "realisations such as ITRF2000)")
    ts = f.first["TIME_SYSTEM"]
    if ts.value not in TIME_SYSTEMS:
        raise OpmError(f"{source}: line {ts.line}: TIME_SYSTEM = {ts.value}, expected one of "
                       f"{', '.join(TIME_SYSTEMS)}")


def _maneuvers(f: _Fields, source, time_system):
    """The maneuver blocks: each opened by MAN_EPOCH_IGNITION, each keyword once, MAN_REF_FRAME and
    MAN_DV_1..3 given (MAN_DURATION 0 s, MAN_DELTA_MASS None when left out)."""
    blocks = []
    for key, item in f.all:
        if key not in OPM_KEYWORDS["maneuver"]:
            continue
        if key == "MAN_EPOCH_IGNITION":
            blocks.append({})
        elif not blocks:
            raise OpmError(f"{source}: line {item.line}: {key} before MAN_EPOCH_IGNITION, expected a maneuver block "
                           "opened by MAN_EPOCH_IGNITION")
        if key in blocks[-1]:
            raise OpmError(f"{source}: line {item.line}: {key} twice in one maneuver block, expected it once")
        blocks[-1][key] = item
    out = []
    for block in blocks:
        opened = block["MAN_EPOCH_IGNITION"]
        missing = [k for k in ("MAN_REF_FRAME", "MAN_DV_1", "MAN_DV_2", "MAN_DV_3") if k not in block]
        if missing:
            raise OpmError(f"{source}: line {opened.line}: maneuver block without {missing[0]}, expected "
                           "MAN_EPOCH_IGNITION, MAN_REF_FRAME, MAN_DV_1, MAN_DV_2, MAN_DV_3 (MAN_DURATION and "
                           "MAN_DELTA_MASS may be left out)")
        frame = block["MAN_REF_FRAME"]
        if frame.value.upper() not in LOCAL_FRAMES and canonical_frame(frame.value) is None:
            raise OpmError(f"{source}: line {frame.line}: MAN_REF_FRAME = {frame.value}, expected RTN or a frame of "
                           f"the state ({', '.join(INERTIAL_FRAMES + ROTATED_FRAMES)})")
        values = {k: _number(k, block[k], source) for k in block if k in _QUANTITY}
        local = frame.value.upper() in LOCAL_FRAMES
        out.append(Maneuver(_epoch(opened, "MAN_EPOCH_IGNITION", time_system, source),
                            tuple(values[f"MAN_DV_{i}"] for i in (1, 2, 3)), values.get("MAN_DURATION", 0.0),
                            values.get("MAN_DELTA_MASS"), frame="RTN" if local else frame.value))
    return tuple(out)


def _state(f: _Fields, source, comments=()) -> OpmState:
    _check_metadata(f, source)
    numbers = {key: _number(key, item, source) for key, item in f.all if key in _QUANTITY
               and key not in OPM_KEYWORDS["maneuver"]}
    ts = f.first["TIME_SYSTEM"].value
    epoch = _epoch(f.first["EPOCH"], "EPOCH", ts, source)
    frame_epoch = (_epoch(f.first["REF_FRAME_EPOCH"], "REF_FRAME_EPOCH", ts, source)
                   if "REF_FRAME_EPOCH" in f.first else None)
    mans = _maneuvers(f, source, ts)
    r = np.array([numbers[k] for k in ("X", "Y", "Z")])
    v = np.array([numbers[k] for k in ("X_DOT", "Y_DOT", "Z_DOT")])
    return OpmState(f.first["OBJECT_NAME"].value, f.first["OBJECT_ID"].value, epoch, r, v,
                    f.first["REF_FRAME"].value, ts, mass_kg=numbers.get("MASS"),
                    drag_area_m2=numbers.get("DRAG_AREA"), drag_coeff=numbers.get("DRAG_COEFF"), maneuvers=mans,
                    comments=tuple(comments), ref_frame_epoch_tai_s=frame_epoch)


def read_opm_text(text: str, source: str = "OPM") -> OpmState:
    """Check and read an OPM (KVN or XML, by its first character); raises :class:`OpmError`."""
    is_xml = text.lstrip().startswith("<")
    return _state(_xml_fields(text, source) if is_xml else _kvn_fields(text, source), source)


def read_opm(path) -> OpmState:
    """Check and read an OPM file (KVN or XML); raises :class:`OpmError` with a one-line message."""
    return read_opm_text(read_user_file(path, "OPM", OpmError), str(path))
