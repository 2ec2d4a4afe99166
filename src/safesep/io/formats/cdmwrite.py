"""Writing CCSDS Conjunction Data Messages (CCSDS 508.0-B-1), KVN or NDM/XML 4.0 (the CDM 1.0
schema), from a :class:`safesep.io.formats.cdm.Cdm` (reading: :mod:`safesep.io.formats.cdm`).

States are written in km and km/s, covariances in m**2, m**2/s, m**2/s**2, each number with the
shortest text that reads back to the same float (Python's repr); the relative position and
velocity of object 2 with respect to object 1 in object 1's RTN axes (the rotation alone, as
for the covariances). The combined hard-body radius goes into the relative block's first
comment as NASA CARA writes it, ``COMMENT HBR = 1.5`` [m]. Orekit's CDM parser reads both
forms back in the tests (``tests/test_conjunction_cdm.py``).

>>> import numpy as np
>>> from safesep.io.formats.cdm import Cdm, CdmObject
>>> o = CdmObject("SAT", "1", r_m=np.array([7e6, 0.0, 0.0]), v_m_s=np.array([0.0, 7.5e3, 0.0]),
...               cov_rtn=np.eye(6))
>>> print(cdm_text(Cdm(1e8, (o, o), hbr_m=2.0)).splitlines()[4])
COMMENT HBR = 2.0
"""

from __future__ import annotations

import numpy as np

from ...physics.roe import rtn_basis
from ...physics.timescales import tai_s_to_iso
from .cdm import COVARIANCE_KEYS, Cdm, CdmObject, covariance_units

__all__ = ["cdm_text", "XML_SCHEMA_LOCATION", "relative_rtn"]

#: The NDM/XML 4.0.0 master schema (SANA registry), named in each XML file.
XML_SCHEMA_LOCATION = "https://sanaregistry.org/r/ndmxml_unqualified/ndmxml-4.0.0-master-4.0.xsd"
_RTN = ("R", "T", "N", "RDOT", "TDOT", "NDOT")
_KM = 1e3


def _num(x):
    return repr(float(x) + 0.0)   # + 0.0: no negative zero


def relative_rtn(o1: CdmObject, o2: CdmObject):
    """Position [m] and velocity [m/s] ``(3,)`` of object 2 relative to object 1 in object 1's
    RTN axes (rotation only)."""
    e = np.stack(rtn_basis(o1.r_m, o1.v_m_s))                       # rows: R, T, N
    return e @ (np.asarray(o2.r_m) - o1.r_m), e @ (np.asarray(o2.v_m_s) - o1.v_m_s)


def _header(cdm: Cdm):
    creation = cdm.tca_tai_s if cdm.creation_tai_s is None else cdm.creation_tai_s
    out = [("CCSDS_CDM_VERS", "1.0", None)] + [("COMMENT", c, None) for c in cdm.comments]
    out += [("CREATION_DATE", tai_s_to_iso(creation, "UTC", 6), None), ("ORIGINATOR", cdm.originator, None)]
    if cdm.message_for:
        out.append(("MESSAGE_FOR", cdm.message_for, None))
    return out + [("MESSAGE_ID", cdm.message_id, None)]


def _relative(cdm: Cdm):
    o1, o2 = cdm.objects
    dr, dv = relative_rtn(o1, o2)
    miss = float(np.linalg.norm(o2.r_m - o1.r_m)) if cdm.miss_distance_m is None else cdm.miss_distance_m
    speed = float(np.linalg.norm(o2.v_m_s - o1.v_m_s)) if cdm.relative_speed_m_s is None else cdm.relative_speed_m_s
    out = [("COMMENT", f"HBR = {_num(cdm.hbr_m)}", None)] if cdm.hbr_m is not None else []
    out += [("TCA", tai_s_to_iso(cdm.tca_tai_s, "UTC", 6), None), ("MISS_DISTANCE", _num(miss), "m"),
            ("RELATIVE_SPEED", _num(speed), "m/s")]
    out += [(f"RELATIVE_POSITION_{a}", _num(x), "m") for a, x in zip("RTN", dr)]
    out += [(f"RELATIVE_VELOCITY_{a}", _num(x), "m/s") for a, x in zip("RTN", dv)]
    if cdm.collision_probability is not None:
        out.append(("COLLISION_PROBABILITY", _num(cdm.collision_probability), None))
        if cdm.collision_probability_method:
            out.append(("COLLISION_PROBABILITY_METHOD", cdm.collision_probability_method, None))
    return out


def _metadata(o: CdmObject, k):
    out = [
        ("OBJECT", f"OBJECT{k}", None), ("OBJECT_DESIGNATOR", o.object_designator, None),
        ("CATALOG_NAME", o.catalog_name, None), ("OBJECT_NAME", o.object_name, None),
        ("INTERNATIONAL_DESIGNATOR", o.international_designator, None)]
    if o.object_type:
        out.append(("OBJECT_TYPE", o.object_type, None))
    return out + [("EPHEMERIS_NAME", o.ephemeris_name, None), ("COVARIANCE_METHOD", o.covariance_method, None),
                  ("MANEUVERABLE", o.maneuverable, None), ("REF_FRAME", o.ref_frame, None)]


def _state(o: CdmObject):
    r, v = np.asarray(o.r_m, dtype=float) / _KM, np.asarray(o.v_m_s, dtype=float) / _KM
    return ([("COMMENT", c, None) for c in o.comments] + [(k, _num(x), "km") for k, x in zip(("X", "Y", "Z"), r)]
            + [(k, _num(x), "km/s") for k, x in zip(("X_DOT", "Y_DOT", "Z_DOT"), v)])


def _covariance(o: CdmObject):
    c = np.asarray(o.cov_rtn, dtype=float)
    out = []
    for key in COVARIANCE_KEYS:
        i, j = (_RTN.index(p) for p in key[1:].split("_", 1))
        out.append((key, _num(0.5 * (c[i, j] + c[j, i])), covariance_units(key)))
    return out


def _kvn(cdm: Cdm):
    lines = []

    def add(items):
        for key, value, unit in items:
            if key == "COMMENT":
                lines.append(f"COMMENT {value}")
            else:
                lines.append(f"{key:<35}= {value}" + (f" [{unit}]" if unit else ""))

    add(_header(cdm))
    add(_relative(cdm))
    for k, o in enumerate(cdm.objects, start=1):
        add(_metadata(o, k))
        add(_state(o))
        add(_covariance(o))
    return "\n".join(lines) + "\n"


def _xml(cdm: Cdm):
    from lxml import etree

    xsi = "http://www.w3.org/2001/XMLSchema-instance"
    root = etree.Element("cdm", nsmap={"xsi": xsi}, id="CCSDS_CDM_VERS", version="1.0")
    root.set(f"{{{xsi}}}noNamespaceSchemaLocation", XML_SCHEMA_LOCATION)

    def add(parent, items):
        for key, value, unit in items:
            el = etree.SubElement(parent, key)
            el.text = value
            if unit:
                el.set("units", unit)

    add(etree.SubElement(root, "header"), _header(cdm)[1:])
    body = etree.SubElement(root, "body")
    rel = etree.SubElement(body, "relativeMetadataData")
    items = _relative(cdm)
    vector = [it for it in items if it[0][:11] in ("RELATIVE_PO", "RELATIVE_VE")]
    add(rel, [it for it in items if it not in vector and not it[0].startswith("COLLISION_")])
    add(etree.SubElement(rel, "relativeStateVector"), vector)
    add(rel, [it for it in items if it[0].startswith("COLLISION_")])
    for k, o in enumerate(cdm.objects, start=1):
        seg = etree.SubElement(body, "segment")
        add(etree.SubElement(seg, "metadata"), _metadata(o, k))
        data = etree.SubElement(seg, "data")
        add(etree.SubElement(data, "stateVector"), _state(o))
        add(etree.SubElement(data, "covarianceMatrix"), _covariance(o))
    return etree.tostring(root, pretty_print=True, xml_declaration=True, encoding="UTF-8").decode("utf-8")


def cdm_text(cdm: Cdm, xml=False) -> str:
    """The CDM text of ``cdm``: KVN (default) or NDM/XML 4.0 with ``xml``."""
    return _xml(cdm) if xml else _kvn(cdm)
