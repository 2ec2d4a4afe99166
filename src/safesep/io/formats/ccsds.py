"""CCSDS Orbit Data Messages (CCSDS 502.0-B-3): OPM and OEM writing (KVN and XML); an OPM is read by
:mod:`safesep.io.formats.opm`.

The format itself is the ``ccsds-ndm`` library's (its NDM/XML 4.0.0 object model, OPM 3.0 and
OEM 3.0, and its KVN and XML writers and readers). This module maps safesep's states and
maneuvers (SI: m, m/s, kg, seconds of TAI) onto that model, with the CCSDS units (km, km/s)
and UTC epochs. ``ccsds-ndm`` 3.1.1 ships no XSD
schema files, so XML is checked by its xsdata bindings (generated from the CCSDS schemas) and
by Orekit in the tests, not against the XSD itself.

ccsds-ndm is GPL-3.0 and safesep MIT: it is the optional extra ``safesep[ccsds]``. Without it
``safesep export`` fails with one line saying how to install it (:func:`require_ndm`), and
``safesep run`` writes its report without the CCSDS plan.

>>> import numpy as np
>>> s = OpmState("SAT", "UNKNOWN", 1e8, np.array([7e6, 0.0, 0.0]), np.array([0.0, 7.5e3, 0.0]))
>>> opm_text(s, originator="SAFESEP", creation_tai_s=1e8).split()[:3]
['CCSDS_OPM_VERS', '=', '3.0']
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...physics.timescales import tai_s_to_iso

__all__ = ["Maneuver", "OpmState", "OemSegmentData", "OpmError", "opm_model", "oem_model", "opm_text",
           "oem_text", "XML_SCHEMA_LOCATION", "ndm_available", "require_ndm", "CcsdsUnavailableError", "ENABLE_TEXT"]
#: The NDM/XML 4.0.0 master schema (SANA registry), named in each XML file.
XML_SCHEMA_LOCATION = "https://sanaregistry.org/r/ndmxml_unqualified/ndmxml-4.0.0-master-4.0.xsd"
#: Digits of the seconds in epochs written (microseconds).
EPOCH_DIGITS = 6
_KM = 1e3


@dataclass(frozen=True)
class Maneuver:
    """An impulsive maneuver: ignition [s TAI since J2000 TAI], duration [s], dv [m/s] in RTN (or, as
    read from another tool's OPM, in the inertial or rotated ``frame`` it names), dmass [kg]."""

    epoch_ignition_tai_s: float
    dv_rtn_m_s: tuple
    duration_s: float = 0.0
    delta_mass_kg: float | None = None
    comments: tuple = ()
    frame: str = "RTN"


@dataclass(frozen=True)
class OpmState:
    """A state vector message: position [m] and velocity [m/s] at ``epoch_tai_s`` in ``ref_frame``
    (safesep writes EME2000; another tool's OPM may give a frame of :mod:`safesep.io.formats.frames`, taken at
    ``ref_frame_epoch_tai_s`` if it names one)."""

    object_name: str
    object_id: str
    epoch_tai_s: float
    r_m: np.ndarray
    v_m_s: np.ndarray
    ref_frame: str = "EME2000"
    time_system: str = "UTC"
    mass_kg: float | None = None
    drag_area_m2: float | None = None
    drag_coeff: float | None = None
    maneuvers: tuple = ()
    comments: tuple = ()
    ref_frame_epoch_tai_s: float | None = None


@dataclass(frozen=True)
class OemSegmentData:
    """One OEM segment: times [s TAI since J2000 TAI] ``(T,)``, positions [m] and velocities [m/s] ``(3, T)``."""

    object_name: str
    object_id: str
    tai_s: np.ndarray
    r_m: np.ndarray
    v_m_s: np.ndarray
    comments: tuple = ()
    interpolation: str = "HERMITE"
    interpolation_degree: int = 7
    ref_frame: str = "EME2000"
    time_system: str = "UTC"


class OpmError(InputError):
    """A malformed OPM; the message is one line naming the file, the line or keyword and what was expected."""

    def __init__(self, message):
        Exception.__init__(self, message)
        self.field = "carrier_opm"


#: How to install the optional CCSDS writer and reader (ccsds-ndm is GPL-3.0; safesep is MIT).
ENABLE_TEXT = "pip install 'safesep[ccsds]' (ccsds-ndm, GPL-3.0)"


class CcsdsUnavailableError(InputError):
    """The optional ``ccsds`` extra (ccsds-ndm) is not installed; the message is one line."""

    def __init__(self, what):
        Exception.__init__(self, f"{what} needs ccsds-ndm, which is not installed: {ENABLE_TEXT}")
        self.field, self.value, self.unit, self.allowed = what, None, "-", "the 'ccsds' extra installed"


def ndm_available() -> bool:
    """Whether ccsds-ndm (the optional ``ccsds`` extra) is importable."""
    return importlib.util.find_spec("ccsds_ndm") is not None


def require_ndm(what):
    """Raise :class:`CcsdsUnavailableError` naming ``what`` unless ccsds-ndm is installed."""
    if not ndm_available():
        raise CcsdsUnavailableError(what)


def _m():
    from ccsds_ndm.models import ndmxml4

    return ndmxml4


def _header(originator, creation_tai_s, comments, message_id=None):
    m = _m()
    return m.OdmHeader(comment=list(comments), creation_date=tai_s_to_iso(creation_tai_s, "UTC", 3),
                       originator=originator, message_id=message_id)


def opm_model(state: OpmState, originator: str, creation_tai_s: float, header_comments=(), message_id=None):
    """The ``ccsds_ndm`` OPM 3.0 object of ``state`` (state vector, spacecraft parameters, maneuvers)."""
    m = _m()
    ts = state.time_system
    pos = [m.PositionTypeUo(value=float(x) / _KM, units=m.PositionUnits.KM) for x in state.r_m]
    vel = [m.VelocityTypeUo(value=float(x) / _KM, units=m.VelocityUnits.KM_S) for x in state.v_m_s]
    sv = m.StateVectorType(epoch=tai_s_to_iso(state.epoch_tai_s, ts, EPOCH_DIGITS), x=pos[0], y=pos[1], z=pos[2],
                           x_dot=vel[0], y_dot=vel[1], z_dot=vel[2])
    sc = None
    if state.mass_kg is not None:
        sc = m.SpacecraftParametersType(
            mass=m.MassType(value=float(state.mass_kg), units=m.MassUnits.KG),
            drag_area=None if state.drag_area_m2 is None else m.AreaType(value=float(state.drag_area_m2),
                                                                         units=m.AreaUnits.M_2),
            drag_coeff=None if state.drag_coeff is None else float(state.drag_coeff))
    mans = []
    for man in state.maneuvers:
        dv = [m.VelocityTypeUo(value=float(x) / _KM + 0.0, units=m.VelocityUnits.KM_S) for x in man.dv_rtn_m_s]
        dm = 0.0 if man.delta_mass_kg is None else -abs(float(man.delta_mass_kg))
        mans.append(m.ManeuverParametersType(
            comment=list(man.comments), man_epoch_ignition=tai_s_to_iso(man.epoch_ignition_tai_s, ts, EPOCH_DIGITS),
            man_duration=m.DurationType(value=float(man.duration_s), units=m.TimeUnits.S),
            man_delta_mass=m.DeltamassTypeZ(value=dm, units=m.MassUnits.KG), man_ref_frame="RTN",
            man_dv_1=dv[0], man_dv_2=dv[1], man_dv_3=dv[2]))
    meta = m.OpmMetadata(comment=list(state.comments), object_name=state.object_name, object_id=state.object_id,
                         center_name="EARTH", ref_frame=state.ref_frame, time_system=ts)
    data = m.OpmData(state_vector=sv, spacecraft_parameters=sc, maneuver_parameters=mans)
    return m.Opm(header=_header(originator, creation_tai_s, header_comments, message_id),
                 body=m.OpmBody(segment=m.OpmSegment(metadata=meta, data=data)))


def oem_model(segments, originator: str, creation_tai_s: float, header_comments=(), message_id=None):
    """The ``ccsds_ndm`` OEM 3.0 object of ``segments`` (a sequence of :class:`OemSegmentData`)."""
    m = _m()
    out = []
    for seg in segments:
        ts = seg.time_system
        epochs = [tai_s_to_iso(t, ts, EPOCH_DIGITS) for t in seg.tai_s]
        r_km = np.asarray(seg.r_m, dtype=float) / _KM
        v_km_s = np.asarray(seg.v_m_s, dtype=float) / _KM
        svs = [m.StateVectorAccType(epoch=e, x=m.PositionTypeUo(value=float(r_km[0, j])),
                                    y=m.PositionTypeUo(value=float(r_km[1, j])),
                                    z=m.PositionTypeUo(value=float(r_km[2, j])),
                                    x_dot=m.VelocityTypeUo(value=float(v_km_s[0, j])),
                                    y_dot=m.VelocityTypeUo(value=float(v_km_s[1, j])),
                                    z_dot=m.VelocityTypeUo(value=float(v_km_s[2, j])))
               for j, e in enumerate(epochs)]
        meta = m.OemMetadata(comment=list(seg.comments), object_name=seg.object_name, object_id=seg.object_id,
                             center_name="EARTH", ref_frame=seg.ref_frame, time_system=ts,
                             start_time=epochs[0], stop_time=epochs[-1], interpolation=seg.interpolation,
                             interpolation_degree=int(seg.interpolation_degree))
        out.append(m.OemSegment(metadata=meta, data=m.OemData(state_vector=svs)))
    return m.Oem(header=_header(originator, creation_tai_s, header_comments, message_id),
                 body=m.OemBody(segment=out))


def to_text(model, xml=False) -> str:
    """KVN (default) or XML text of a ``ccsds_ndm`` message object."""
    from ccsds_ndm.mapping import NDMFileFormats
    from ccsds_ndm.ndm_io import NdmIo

    if xml:
        return NdmIo().to_string(model, NDMFileFormats.XML, no_namespace_schema_location=XML_SCHEMA_LOCATION)
    return NdmIo().to_string(model, NDMFileFormats.KVN)


def opm_text(state: OpmState, originator: str, creation_tai_s: float, header_comments=(), xml=False) -> str:
    """OPM text (KVN or XML) of ``state``."""
    return to_text(opm_model(state, originator, creation_tai_s, header_comments), xml)


def oem_text(segments, originator: str, creation_tai_s: float, header_comments=(), xml=False) -> str:
    """OEM text (KVN or XML) of ``segments``."""
    return to_text(oem_model(segments, originator, creation_tai_s, header_comments), xml)
