"""The carrier from a CCSDS Orbit Mean-Elements Message (OMM) of SGP4 mean elements, KVN or XML.

The keywords are those of CCSDS 502.0-B-3 (Orbit Data Messages), Tables 4-1 (header), 4-2
(metadata) and 4-3 (data: mean elements, spacecraft parameters, TLE parameters, covariance,
user-defined parameters). An OMM that SGP4 can use says ``CENTER_NAME = EARTH``,
``REF_FRAME = TEME``, ``TIME_SYSTEM = UTC`` and ``MEAN_ELEMENT_THEORY = SGP4`` and gives
``MEAN_MOTION`` (not ``SEMI_MAJOR_AXIS``), ``NORAD_CAT_ID``, ``BSTAR``, ``MEAN_MOTION_DOT`` and
``MEAN_MOTION_DDOT``. XML is read with lxml, without entities or DTD (as the OPM,
:func:`safesep.io.formats.opm.xml_root`): the header, the segment's metadata, mean elements and TLE
parameters (a ``.csv`` file of the same keywords, CelesTrak's GP format, with
:func:`sgp4.omm.parse_csv`), and the ``Satrec`` made by
:func:`sgp4.omm.initialize`; a KVN file by the small reader here (``KEYWORD = value [unit]``
lines, ``COMMENT`` lines). The first fault is an :class:`OmmError` of one line naming the file
and the line or keyword.
``MEAN_MOTION_DOT`` and ``MEAN_MOTION_DDOT`` are read as :mod:`sgp4.omm` and CelesTrak write them
(the TLE's fields: half the derivative, a sixth of the second one); Orekit reads them as the
derivatives themselves. SGP4 does not use them (only SGP did): the state is the same either way.

>>> read_omm_text("CCSDS_OMM_VERS = 3.0\\nOBJECT_NAME = X", "c.omm")
Traceback (most recent call last):
...
safesep.io.formats.omm.OmmError: c.omm: keyword CREATION_DATE is missing (CCSDS 502.0-B-3 OMM, Table 4-1)
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
import re
from pathlib import Path

from sgp4 import omm as sgp4_omm
from sgp4.api import Satrec

from ...errors import InputError, read_user_bytes, user_text
from ...physics.timescales import tai_s_to_utc_iso, utc_iso_to_tai_s
from .tle import ElementSet, TleError

__all__ = ["OmmError", "read_omm", "read_omm_text", "OMM_KEYWORDS"]

#: The OMM's keywords by table of CCSDS 502.0-B-3 (those of 4-3 with a ``C`` or ``O`` there may be
#: absent; covariance ``CX_X``.. and ``USER_DEFINED_*`` are accepted and not used).
OMM_KEYWORDS = {
    "4-1": ("CCSDS_OMM_VERS", "CLASSIFICATION", "CREATION_DATE", "ORIGINATOR", "MESSAGE_ID"),
    "4-2": ("OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "REF_FRAME_EPOCH", "TIME_SYSTEM",
            "MEAN_ELEMENT_THEORY"),
    "4-3": ("EPOCH", "SEMI_MAJOR_AXIS", "MEAN_MOTION", "ECCENTRICITY", "INCLINATION", "RA_OF_ASC_NODE",
            "ARG_OF_PERICENTER", "MEAN_ANOMALY", "GM", "MASS", "SOLAR_RAD_AREA", "SOLAR_RAD_COEFF", "DRAG_AREA",
            "DRAG_COEFF", "EPHEMERIS_TYPE", "CLASSIFICATION_TYPE", "NORAD_CAT_ID", "ELEMENT_SET_NO", "REV_AT_EPOCH",
            "BSTAR", "BTERM", "MEAN_MOTION_DOT", "MEAN_MOTION_DDOT", "AGOM", "COV_REF_FRAME"),
}
_REQUIRED = {"4-1": ("CCSDS_OMM_VERS", "CREATION_DATE", "ORIGINATOR"),
             "4-2": ("OBJECT_NAME", "OBJECT_ID", "CENTER_NAME", "REF_FRAME", "TIME_SYSTEM", "MEAN_ELEMENT_THEORY"),
             "4-3": ("EPOCH", "ECCENTRICITY", "INCLINATION", "RA_OF_ASC_NODE", "ARG_OF_PERICENTER", "MEAN_ANOMALY")}
#: What SGP4 needs (Table 4-3's conditional keywords for MEAN_ELEMENT_THEORY = SGP4).
_FOR_SGP4 = ("MEAN_MOTION", "NORAD_CAT_ID", "BSTAR", "MEAN_MOTION_DOT", "MEAN_MOTION_DDOT")
#: Table 4-3's defaults of the TLE parameters that may be left out.
_DEFAULTS = {"EPHEMERIS_TYPE": "0", "CLASSIFICATION_TYPE": "U", "ELEMENT_SET_NO": "999", "REV_AT_EPOCH": "0"}
#: Values SGP4 needs: keyword -> allowed values.
_VALUES = {"CENTER_NAME": ("EARTH",), "REF_FRAME": ("TEME",), "TIME_SYSTEM": ("UTC",),
           "MEAN_ELEMENT_THEORY": ("SGP4", "SGP/SGP4")}
#: Numbers: keyword -> (low, high, unit, whether the high bound is excluded); None: any finite number.
_NUMBERS = {"MEAN_MOTION": (0.0, 17.0, "rev/day", False), "ECCENTRICITY": (0.0, 1.0, "-", True),
            "INCLINATION": (0.0, 180.0, "deg", False), "RA_OF_ASC_NODE": (0.0, 360.0, "deg", False),
            "ARG_OF_PERICENTER": (0.0, 360.0, "deg", False), "MEAN_ANOMALY": (0.0, 360.0, "deg", False),
            "BSTAR": None, "MEAN_MOTION_DOT": None, "MEAN_MOTION_DDOT": None}
#: Whole numbers: keyword -> largest value (sgp4's Satrec: satellite numbers up to Alpha-5's 339999, C ints).
_WHOLE = {"NORAD_CAT_ID": 339999, "EPHEMERIS_TYPE": 9, "ELEMENT_SET_NO": 9999, "REV_AT_EPOCH": 2**31 - 1}
#: What a CSV of OMM keywords (CelesTrak's GP format) leaves out: SGP4 elements, TEME, UTC, about the Earth.
_CSV_IMPLIED = {"CCSDS_OMM_VERS": ("3.0", ""), "CREATION_DATE": ("", ""), "ORIGINATOR": ("", ""),
                "CENTER_NAME": ("EARTH", ""), "REF_FRAME": ("TEME", ""), "TIME_SYSTEM": ("UTC", ""),
                "MEAN_ELEMENT_THEORY": ("SGP4", "")}
_KVN_LINE = re.compile(r"([A-Z][A-Z0-9_]*)\s*=\s*(.*?)\s*(?:\[[^\]]*\])?\s*")
_OTHER = re.compile(r"C[XYZ](?:_DOT)?_[XYZ](?:_DOT)?|USER_DEFINED_[A-Za-z0-9_]+")


class OmmError(TleError):
    """A malformed or unusable OMM; the message is one line naming the file and the line or keyword."""

    def __init__(self, message):
        super().__init__(message, field="carrier_omm")


def _kvn_fields(text, source):
    known = {k for keys in OMM_KEYWORDS.values() for k in keys}
    fields = {}
    for n, raw in enumerate(text.split("\n"), start=1):
        line = raw.strip()
        if not line or line.startswith("COMMENT"):
            continue
        m = _KVN_LINE.fullmatch(line)
        if m is None:
            raise OmmError(f"{source}: line {n}: {line[:60]!r}, expected KEYWORD = value (KVN) or a COMMENT line")
        key, value = m.group(1), m.group(2)
        if key not in known and not _OTHER.fullmatch(key):
            raise OmmError(f"{source}: line {n}: unknown keyword {key} (CCSDS 502.0-B-3 OMM, Tables 4-1 to 4-3)")
        if key in fields:
            raise OmmError(f"{source}: line {n}: keyword {key} given twice")
        fields[key] = (value, f"line {n}: ")
    return fields


#: The parts of an XML OMM segment that SGP4's elements come from (CCSDS 502.0-B-3 OMM, NDM/XML).
_XML_PARTS = ("metadata", "data/meanElements", "data/tleParameters")


def _xml_fields(text, source):
    """The header's, metadata's, mean elements' and TLE parameters' keywords of an XML OMM of one
    segment (read without entities or DTD, :func:`safesep.io.formats.opm.xml_root`), each with its line."""
    from lxml import etree

    from .opm import xml_root

    def children(element, path):  # by local name: an XML OMM may or may not put its elements in a namespace
        return element.xpath("/".join(f"*[local-name()='{name}']" for name in path.split("/")))

    root = xml_root(text, source, "OMM", OmmError)
    if etree.QName(root).localname != "omm":
        raise OmmError(f"{source}: the XML root element is <{etree.QName(root).localname}>, expected <omm> (an "
                       "NDM/XML OMM)")
    segments = children(root, "body/segment")
    if len(segments) != 1:
        raise OmmError(f"{source}: {len(segments)} <segment> elements in <body>, expected one (the carrier)")
    fields = {}
    if root.get("version") is not None:  # NDM/XML: <omm id="CCSDS_OMM_VERS" version="3.0">
        fields["CCSDS_OMM_VERS"] = (root.get("version"), f"line {root.sourceline}: ")
    parts = [(children(root, "header") or [None])[0]] + [(children(segments[0], p) or [None])[0] for p in _XML_PARTS]
    for name, part in zip(("header",) + _XML_PARTS, parts):
        if part is None and name != "header":
            raise OmmError(f"{source}: line {segments[0].sourceline}: the <segment> has no <{name.replace('/', '><')}>"
                           ", expected <metadata>, <data><meanElements> and <data><tleParameters> (CCSDS 502.0-B-3 "
                           "OMM: SGP4's elements)")
        for el in ([] if part is None else part):
            key = etree.QName(el).localname if isinstance(el.tag, str) else None
            if key is not None and key != "COMMENT":
                where = f"line {el.sourceline}: "
                if key in fields:
                    raise OmmError(f"{source}: {where}keyword {key} given twice")
                fields[key] = ((el.text or "").strip(), where)
    return fields


def _csv_fields(text, source):
    """The one row of a CSV of OMM keywords (CelesTrak's GP format, :func:`sgp4.omm.parse_csv`): SGP4
    elements in TEME and UTC by that format's definition, so its missing header and metadata are filled."""
    try:
        rows = list(sgp4_omm.parse_csv(io.StringIO(text)))
    except csv.Error as exc:
        raise OmmError(f"{source}: not a valid CSV file ({exc})") from None
    if len(rows) != 1:
        raise OmmError(f"{source}: {len(rows)} rows of elements, expected one (the carrier) below the header row")
    given = {k: ((v or "").strip(), "") for k, v in rows[0].items() if k is not None}
    return {**_CSV_IMPLIED, **given}


def _checked(fields, source):
    """The fields SGP4 needs, as text, after the checks of the module's text."""
    for table, keys in _REQUIRED.items():
        for key in keys:
            if key not in fields:
                raise OmmError(f"{source}: keyword {key} is missing (CCSDS 502.0-B-3 OMM, Table {table})")
    for key in ("OBJECT_NAME", "OBJECT_ID"):
        value, where = fields[key]
        if not value:
            raise OmmError(f"{source}: {where}{key} is empty, expected the carrier's " + (
                "name" if key == "OBJECT_NAME" else "identifier (e.g. its international designator 1998-067A)"))
    for key, allowed in _VALUES.items():
        value, where = fields[key]
        if value.upper() not in allowed:
            raise OmmError(f"{source}: {where}{key} = {value}, expected {' or '.join(allowed)} (an SGP4 element set)")
    for key in _FOR_SGP4:
        if key not in fields:
            extra = " (SEMI_MAJOR_AXIS is not an SGP4 element)" if key == "MEAN_MOTION" else ""
            raise OmmError(f"{source}: keyword {key} is missing: MEAN_ELEMENT_THEORY = SGP4 needs it{extra}")
    out = {k: v for k, (v, _) in fields.items()}
    for key, default in _DEFAULTS.items():
        out.setdefault(key, default)
    for key, bounds in _NUMBERS.items():
        value, where = fields[key]
        try:
            x = float(value)
        except ValueError:
            x = math.nan
        if not math.isfinite(x):
            raise OmmError(f"{source}: {where}{key} = {value}, expected a finite number")
        if bounds is not None:
            low, high, unit, open_high = bounds
            ok = low <= x < high if open_high else (low < x <= high if key == "MEAN_MOTION" else low <= x <= high)
            if not ok:
                rng = (f"[{low:g}, {high:g})" if open_high else f"(0, {high:g}]" if key == "MEAN_MOTION"
                       else f"[{low:g}, {high:g}]")
                u = "" if unit == "-" else f" {unit}"
                raise OmmError(f"{source}: {where}{key} = {value}{u}, expected a value in {rng}{u}")
    for key, high in _WHOLE.items():
        if not re.fullmatch(r"[0-9]{1,10}", out[key].strip()) or int(out[key]) > high:
            raise OmmError(f"{source}: {fields.get(key, ('', ''))[1]}{key} = {out[key]}, expected a whole number "
                           f"in [0, {high}]")
    if out["CLASSIFICATION_TYPE"] not in ("U", "C", "S"):
        raise OmmError(f"{source}: {fields.get('CLASSIFICATION_TYPE', ('', ''))[1]}CLASSIFICATION_TYPE = "
                       f"{out['CLASSIFICATION_TYPE']}, expected U, C or S")
    try:
        epoch_tai_s = utc_iso_to_tai_s(out["EPOCH"])
    except InputError:
        raise OmmError(f"{source}: {fields['EPOCH'][1]}EPOCH = {out['EPOCH']}, expected a UTC date "
                       "(YYYY-MM-DDThh:mm:ss.d)") from None
    out["EPOCH"] = tai_s_to_utc_iso(epoch_tai_s, 6)  # the form sgp4.omm.initialize reads
    if out["EPOCH"][17:19] == "60":  # SGP4's epoch is a day count of UTC days of 86400 s: no leap second
        raise OmmError(f"{source}: {fields['EPOCH'][1]}EPOCH = {fields['EPOCH'][0]}, expected an epoch outside a "
                       "leap second (SGP4 counts days of 86400 s, which have no second 60)")
    return out


def read_omm_text(text: str, source: str = "OMM", sha256: str | None = None) -> ElementSet:
    """The checked :class:`safesep.io.formats.tle.ElementSet` of an OMM's text (KVN; XML when it starts with '<'; a
    CSV of OMM keywords, CelesTrak's GP format, when ``source`` ends in ``.csv``);
    ``sha256``: the file's (of its text's UTF-8 bytes when None)."""
    if text.lstrip().startswith("<"):
        fields = _xml_fields(text, source)
    elif str(source).lower().endswith(".csv"):
        fields = _csv_fields(text, source)
    else:
        fields = _kvn_fields(text, source)
    out = _checked(fields, source)
    sat = Satrec()
    sgp4_omm.initialize(sat, out)
    digest = sha256 or hashlib.sha256(text.encode("utf-8")).hexdigest()
    return ElementSet(sat, out["EPOCH"], out["OBJECT_NAME"], out["OBJECT_ID"], "OMM",
                      f"OMM {Path(source).name} of satellite {int(out['NORAD_CAT_ID'])}", digest)


def read_omm(path) -> ElementSet:
    """Check and read an OMM file (KVN or XML); an :class:`OmmError` with a one-line message. The file
    is read once: its SHA-256 is that of the bytes read (a pipe's too)."""
    data = read_user_bytes(path, "OMM", OmmError)
    return read_omm_text(user_text(data, path, "OMM", OmmError), str(path), hashlib.sha256(data).hexdigest())
