"""CCSDS Conjunction Data Messages (CDM, CCSDS 508.0-B-1), KVN and XML: reading (this module)
and writing (:mod:`safesep.io.formats.cdmwrite`).

A CDM gives the time of closest approach (TCA) and, for each of its two objects, the inertial
state at TCA (X..Z_DOT [km, km/s] in REF_FRAME) and the 6x6 position-velocity covariance in the
object's RTN frame (CR_R .. CNDOT_NDOT [m**2, m**2/s, m**2/s**2]; the drag and SRP rows, if
given, are not used). The combined hard-body radius is not a CDM keyword: NASA CARA's files give
it as a comment, ``COMMENT HBR = 15.0`` [m], which is read where present (else the caller gives
it, ``--hbr-m``). CARA's sample files are read as distributed: their RELATIVE_VELOCITY_* lines
carry the unit [m] and their OD-parameter lines NaN; such informative keywords are not used
(the relative state is computed from the two states), so their units are not checked. The
keywords that are used must have their CCSDS unit, if a unit is given.

Errors are one line naming the file, the line (or keyword) and what was expected
(:class:`CdmError`, an :class:`safesep.errors.InputError`).

>>> from safesep.io.formats.cdmwrite import cdm_text
>>> import numpy as np
>>> o1 = CdmObject("SAT1", "1", r_m=np.array([7e6, 0.0, 0.0]), v_m_s=np.array([0.0, 7.5e3, 0.0]),
...                cov_rtn=np.diag([100.0, 400.0, 25.0, 1e-4, 1e-4, 1e-4]))
>>> o2 = CdmObject("SAT2", "2", r_m=np.array([7e6, 0.0, 150.0]), v_m_s=np.array([0.0, 7.5e3, 0.1]),
...                cov_rtn=np.diag([100.0, 400.0, 25.0, 1e-4, 1e-4, 1e-4]))
>>> c = read_cdm_text(cdm_text(Cdm(1e8, (o1, o2), hbr_m=1.5)), "x.cdm")
>>> c.hbr_m, c.objects[1].r_m.tolist(), float(c.objects[0].cov_rtn[1, 1])
(1.5, [7000000.0, 0.0, 150.0], 400.0)
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from ...errors import InputError, read_user_file
from ...physics.timescales import iso_to_tai_s
from .kvn import KVN_LINE, Item, float_of, short

__all__ = ["CdmObject", "Cdm", "CdmError", "read_cdm", "read_cdm_text", "COVARIANCE_KEYS", "CDM_FRAMES",
           "covariance_units"]

#: Inertial frames a CDM state may be given in (treated as one frame, as for OPMs: :mod:`safesep.io.formats.ccsds`).
CDM_FRAMES = ("EME2000", "GCRF", "ICRF")
_RTN = ("R", "T", "N", "RDOT", "TDOT", "NDOT")
#: The 21 keywords of the 6x6 RTN covariance's lower triangle, row by row (CCSDS 508.0-B-1 Table 3-6).
COVARIANCE_KEYS = tuple(f"C{_RTN[i]}_{_RTN[j]}" for i in range(6) for j in range(i + 1))
_STATE = ("X", "Y", "Z", "X_DOT", "Y_DOT", "Z_DOT")
_KM = 1e3


def covariance_units(key):
    """The CCSDS unit of a covariance keyword: m**2, m**2/s or m**2/s**2."""
    i, j = (_RTN.index(p) for p in key[1:].split("_", 1))
    dots = (i >= 3) + (j >= 3)
    return ("m**2", "m**2/s", "m**2/s**2")[dots]


_UNITS = {**{k: "km" for k in _STATE[:3]}, **{k: "km/s" for k in _STATE[3:]},
          **{k: covariance_units(k) for k in COVARIANCE_KEYS}, "MISS_DISTANCE": "m", "RELATIVE_SPEED": "m/s"}
_MANDATORY_HEADER = ("CCSDS_CDM_VERS", "TCA")
_MANDATORY_OBJECT = ("OBJECT", "REF_FRAME") + _STATE + COVARIANCE_KEYS
_HBR = re.compile(r"^\s*HBR\s*[=:]?\s*([-+0-9.eE]+)\s*(?:\[\s*m\s*\])?\s*$")


class CdmError(InputError):
    """A malformed CDM; the message is one line naming the file, the line or keyword and what was expected."""

    def __init__(self, message):
        Exception.__init__(self, message)
        self.field, self.value, self.unit, self.allowed = "CDM", None, "-", "a CCSDS 508.0-B-1 CDM"


@dataclass(frozen=True)
class CdmObject:
    """One object of a CDM: inertial state at TCA ``r_m``, ``v_m_s`` ``(3,)`` [m, m/s] and the
    6x6 covariance ``cov_rtn`` in its RTN frame [m, m/s]; the metadata CCSDS requires."""

    object_name: str
    object_designator: str
    r_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    v_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))
    cov_rtn: np.ndarray = field(default_factory=lambda: np.zeros((6, 6)))
    international_designator: str = "UNKNOWN"
    catalog_name: str = "SATCAT"
    ephemeris_name: str = "NONE"
    covariance_method: str = "CALCULATED"
    maneuverable: str = "N/A"
    ref_frame: str = "EME2000"
    object_type: str | None = None
    comments: tuple = ()


@dataclass(frozen=True)
class Cdm:
    """A conjunction: TCA [s TAI since J2000 TAI], the two objects (primary first), the combined
    hard-body radius [m] (``COMMENT HBR``; None where the file has none), and the message's
    informative fields (None where absent)."""

    tca_tai_s: float
    objects: tuple
    hbr_m: float | None = None
    creation_tai_s: float | None = None
    originator: str = "SAFESEP"
    message_id: str = "SAFESEP-CDM"
    message_for: str | None = None
    miss_distance_m: float | None = None
    relative_speed_m_s: float | None = None
    collision_probability: float | None = None
    collision_probability_method: str | None = None
    comments: tuple = ()



def _kvn_blocks(text, source):
    """The KVN lines split at OBJECT keywords: [header+relative, object 1, object 2], each a dict
    keyword -> first Item (comments under "COMMENT", a list)."""
    blocks = [{"COMMENT": []}]
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("COMMENT"):
            blocks[-1]["COMMENT"].append(Item(n, line[len("COMMENT"):].strip()))
            continue
        mt = KVN_LINE.match(line)
        if not mt:
            raise CdmError(f"{source}: line {n}: expected 'KEYWORD = value [unit]', got {short(line)}")
        key = mt.group(1)
        if key == "OBJECT":
            if len(blocks) == 3:
                raise CdmError(f"{source}: line {n}: a third OBJECT, expected two (OBJECT1 and OBJECT2)")
            blocks.append({"COMMENT": []})
        blocks[-1].setdefault(key, Item(n, mt.group(2), mt.group(3)))
    return blocks


def _xml_blocks(text, source):
    from lxml import etree

    try:
        root = etree.fromstring(text.encode("utf-8"), etree.XMLParser(resolve_entities=False, no_network=True))
    except etree.XMLSyntaxError as exc:
        line = exc.position[0] if exc.position else "?"
        raise CdmError(f"{source}: line {line}: not well-formed XML, expected a complete <cdm> document "
                       f"({' '.join(str(exc.msg).split())[:100]})") from None
    if root.getroottree().docinfo.internalDTD is not None or any(isinstance(e, etree._Entity) for e in root.iter()):
        raise CdmError(f"{source}: XML entities (and DOCTYPE declarations) are refused in a CDM; write the values")
    if etree.QName(root).localname != "cdm":
        raise CdmError(f"{source}: line {root.sourceline}: root element <{etree.QName(root).localname}>, "
                       "expected <cdm>")
    blocks = [{"COMMENT": [], "CCSDS_CDM_VERS": Item(root.sourceline, root.get("version", ""))}]

    def leaves(el, block):
        for sub in el.iter():
            if not isinstance(sub.tag, str) or len(sub):
                continue
            name = etree.QName(sub).localname
            if name == "COMMENT":
                block["COMMENT"].append(Item(sub.sourceline, (sub.text or "").strip()))
            elif name.isupper():
                block.setdefault(name, Item(sub.sourceline, (sub.text or "").strip(), sub.get("units")))

    for el in root:
        if not isinstance(el.tag, str):
            continue
        if etree.QName(el).localname == "header":
            leaves(el, blocks[0])
        elif etree.QName(el).localname == "body":
            for part in el:
                if not isinstance(part.tag, str):
                    continue
                if etree.QName(part).localname == "segment":
                    blocks.append({"COMMENT": []})
                    leaves(part, blocks[-1])
                else:
                    leaves(part, blocks[0])
    return blocks



def _number(block, key, source, optional=False):
    item = block.get(key)
    if item is None:
        if optional:
            return None
        raise CdmError(f"{source}: missing mandatory keyword {key}" + (f" [{_UNITS[key]}]" if key in _UNITS else ""))
    want = _UNITS.get(key)
    if want is not None and item.unit is not None and item.unit.strip() != want:
        raise CdmError(f"{source}: line {item.line}: {key} in [{item.unit.strip()}], expected [{want}]")
    value = float_of(item, key, source, CdmError, want)
    if not optional and not np.isfinite(value):
        raise CdmError(f"{source}: line {item.line}: {key} = {item.value}, expected a finite number")
    return value if np.isfinite(value) else None


def _text(block, key, default=None):
    item = block.get(key)
    return default if item is None else item.value


def _hbr(comments, source):
    for c in comments:
        mt = _HBR.match(c.value)
        if mt:
            value = float(mt.group(1))
            if not (np.isfinite(value) and value >= 0.0):
                raise CdmError(f"{source}: line {c.line}: COMMENT HBR = {mt.group(1)}, expected a radius >= 0 [m]")
            return value
    return None


def _object(block, source):
    for key in _MANDATORY_OBJECT:
        if key not in block:
            raise CdmError(f"{source}: object {_text(block, 'OBJECT', '?')}: missing mandatory keyword {key}"
                           + (f" [{_UNITS[key]}]" if key in _UNITS else ""))
    frame = block["REF_FRAME"]
    if frame.value not in CDM_FRAMES:
        raise CdmError(f"{source}: line {frame.line}: REF_FRAME = {frame.value}, expected an inertial frame "
                       f"({', '.join(CDM_FRAMES)})")
    state = np.array([_number(block, k, source) for k in _STATE]) * _KM
    cov = np.zeros((6, 6))
    for key in COVARIANCE_KEYS:
        i, j = (_RTN.index(p) for p in key[1:].split("_", 1))
        cov[i, j] = cov[j, i] = _number(block, key, source)
    return CdmObject(_text(block, "OBJECT_NAME", _text(block, "OBJECT")), _text(block, "OBJECT_DESIGNATOR", "UNKNOWN"),
                     state[:3], state[3:], cov, _text(block, "INTERNATIONAL_DESIGNATOR", "UNKNOWN"),
                     _text(block, "CATALOG_NAME", "SATCAT"), _text(block, "EPHEMERIS_NAME", "NONE"),
                     _text(block, "COVARIANCE_METHOD", "CALCULATED"), _text(block, "MANEUVERABLE", "N/A"),
                     frame.value, _text(block, "OBJECT_TYPE"), tuple(c.value for c in block["COMMENT"]))


def _epoch(block, key, source):
    item = block.get(key)
    if item is None:
        return None
    try:
        return iso_to_tai_s(item.value, "UTC")
    except InputError as exc:
        raise CdmError(f"{source}: line {item.line}: {key} = {item.value}, expected an ISO 8601 epoch in UTC "
                       f"({exc})") from None


def read_cdm_text(text: str, source: str = "CDM") -> Cdm:
    """Check and read a CDM (KVN or XML, detected by its first character); raises :class:`CdmError`."""
    blocks = _xml_blocks(text, source) if text.lstrip().startswith("<") else _kvn_blocks(text, source)
    head = blocks[0]
    for key in _MANDATORY_HEADER:
        if key not in head:
            raise CdmError(f"{source}: missing mandatory keyword {key}")
    if len(blocks) != 3:
        raise CdmError(f"{source}: {len(blocks) - 1} object(s), expected two (OBJECT1 and OBJECT2)")
    objects = tuple(_object(b, source) for b in blocks[1:])
    comments = head["COMMENT"]
    pc = _number(head, "COLLISION_PROBABILITY", source, optional=True) if "COLLISION_PROBABILITY" in head else None
    return Cdm(_epoch(head, "TCA", source), objects, _hbr(comments, source), _epoch(head, "CREATION_DATE", source),
               _text(head, "ORIGINATOR", "UNKNOWN"), _text(head, "MESSAGE_ID", "UNKNOWN"), _text(head, "MESSAGE_FOR"),
               _number(head, "MISS_DISTANCE", source, optional=True),
               _number(head, "RELATIVE_SPEED", source, optional=True), pc,
               _text(head, "COLLISION_PROBABILITY_METHOD"),
               tuple(c.value for c in comments if not _HBR.match(c.value)))


def read_cdm(path) -> Cdm:
    """Check and read a CDM file (KVN or XML); raises :class:`CdmError` with a one-line message."""
    return read_cdm_text(read_user_file(path, "CDM", CdmError), str(path))
