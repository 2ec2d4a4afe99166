"""The carrier of a mission from an inertial state: a CCSDS OPM, a TLE or a CCSDS OMM.

Each source gives one osculating inertial state (position, velocity, epoch); one function,
:func:`carrier_from_state`, makes the mission's carrier from it: its mean elements (first-order
J2 map of :mod:`safesep.dynamics.meanelements`, J2 = 0 for a point-mass force model) become
the carrier's elements, and a note says where they came from. An OPM's state is taken at its
own epoch (which becomes the mission's), rotated into the inertial frame from the OPM's own frame
(:mod:`safesep.io.formats.frames`); a TLE or OMM is propagated with SGP4 to the mission epoch and
rotated from TEME to GCRS (:mod:`safesep.io.formats.tle`). The mission's inertial frame is EME2000/GCRF,
treated as one (:data:`safesep.io.formats.frames.INERTIAL_FRAMES`). Each file is read once, and its
SHA-256 is that of the bytes read (a pipe, ``<(cat f.omm)``, included).

:func:`resolve_carrier` picks the source: a command-line file, else the mission's
``carrier_opm``, ``carrier_tle`` or ``carrier_omm`` key (at most one; files relative to the
mission file's folder).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from ...constants import DEG_RAD, J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from ...dynamics.meanelements import mean_elements_from_cartesian
from ...dynamics.propagation import force_model
from ...errors import InputError
from ...mission.schema import Mission
from ...errors import read_user_bytes, user_text
from ...physics.timescales import tai_s_to_utc_iso, utc_iso_to_tai_s
from . import ccsds
from .frames import frame_text, to_inertial

__all__ = ["carrier_from_state", "carrier_from_opm", "carrier_from_tle", "carrier_from_omm", "resolve_carrier",
           "resolve_carrier_elements", "check_release_epoch", "CARRIER_SOURCES", "mean_j2"]

#: The mission keys that give the carrier's orbit, each replacing the carrier's elements.
CARRIER_SOURCES = ("carrier_opm", "carrier_tle", "carrier_omm")


def mean_j2(forces):
    """J2 of the mean-element map for the force model ``forces`` (0 for a point mass)."""
    return J2_EARTH if forces.zonal_degree >= 2 else 0.0


def _check_bound_orbit(r, v, source, what, error):
    """An ``error`` unless the state is a bound orbit about the Earth: finite, above the Earth's
    surface, moving across the radius, with negative energy."""
    r, v = np.asarray(r, dtype=float), np.asarray(v, dtype=float)
    why = None
    if not (np.all(np.isfinite(r)) and np.all(np.isfinite(v))):
        why = "its position or velocity is not finite"
    elif not np.all(np.abs(np.concatenate([r, v])) < 1e12):
        why = "its position or velocity is beyond 1e9 km or 1e9 km/s"
    elif float(np.linalg.norm(r)) <= R_EARTH_M:
        why = f"its position is {float(np.linalg.norm(r)) / 1e3:g} km from the Earth's centre, inside the Earth"
    elif float(np.linalg.norm(np.cross(r, v))) <= 1e-9 * float(np.linalg.norm(r)) * max(float(np.linalg.norm(v)), 1.0):
        why = "its velocity is zero or along the radius (no orbit plane)"
    elif 0.5 * float(v @ v) - MU_EARTH_M3_S2 / float(np.linalg.norm(r)) >= 0.0:
        why = "its energy is not negative (an escape orbit)"
    if why is not None:
        raise error(f"{source}: the {what}'s state is not a bound orbit about the Earth: {why}")


def carrier_from_state(mission: Mission, r_m, v_m_s, *, source, what, error, note, epoch_tai_s=None, name=None,
                       object_id=None, keep=None) -> tuple[Mission, tuple]:
    """``(mission, notes)``: ``mission`` with the carrier's mean elements from the osculating
    inertial state ``r_m`` (3,) [m], ``v_m_s`` (3,) [m/s] at ``epoch_tai_s`` (the mission's epoch when
    None; else it becomes the mission's epoch), its ``name``/``object_id`` where given, and no
    carrier source key left but ``keep`` ({key: value}, shown in the report's inputs); ``notes``: ``note`` (lines saying where the state came from, each short
    enough for a CCSDS COMMENT line) and a line of the mean elements. ``source`` (a file or key),
    ``what`` ("OPM", "TLE", "OMM") and ``error`` (an :class:`InputError` class taking one message)
    make the one-line errors."""
    for key, value, field, limit in (("OBJECT_NAME", name, "name", 200), ("OBJECT_ID", object_id, "object_id", 64)):
        if value is not None and not 1 <= len(value) <= limit:  # the file's fault, named as the file names it
            raise error(f"{source}: the {what}'s {key} = {value[:70]!r}: must be 1 to {limit} characters (it names "
                        f"the carrier, carrier.{field})")
    _check_bound_orbit(r_m, v_m_s, source, what, error)
    with np.errstate(all="ignore"):  # a state at the model's edges: its elements are checked below
        kep = mean_elements_from_cartesian(np.asarray(r_m, dtype=float), np.asarray(v_m_s, dtype=float),
                                           mean_j2(force_model(mission)))
    if not np.all(np.isfinite(kep)):
        raise error(f"{source}: the {what}'s carrier orbit is outside the model: its mean elements are not "
                    "finite (a near-parabolic or degenerate state)")
    a, e, inc, raan, argp, m = (float(x) for x in kep)
    u = (argp + m) % (2 * math.pi)
    data = {"altitude_m": a - R_EARTH_M, "eccentricity": e, "inclination_deg": inc / DEG_RAD,
            "raan_deg": (raan / DEG_RAD) % 360.0, "argp_deg": (argp / DEG_RAD) % 360.0,
            "u_epoch_deg": (u / DEG_RAD) % 360.0}
    data.update({k: v for k, v in (("name", name), ("object_id", object_id)) if v is not None})
    for key in ("raan_deg", "argp_deg", "u_epoch_deg"):
        if data[key] >= 360.0:
            data[key] = 0.0
    changes = {key: None for key in CARRIER_SOURCES} | dict(keep or {})
    if epoch_tai_s is not None:
        changes["epoch"] = tai_s_to_utc_iso(epoch_tai_s)
    try:
        out = mission.replace(carrier=data, **changes)
    except InputError as exc:
        text = str(exc).removeprefix("mission: ")
        raise error(f"{source}: the {what}'s carrier orbit is outside the model: {text}") from None
    c = out.carrier
    return out, tuple(note) + (f"carrier mean elements at {out.epoch} UTC: altitude {c.altitude_m:.1f} m, "
                               f"e {c.eccentricity:.7f}, i {c.inclination_deg:.5f} deg, RAAN {c.raan_deg:.5f} deg, "
                               f"argp {c.argp_deg:.5f} deg, u {c.u_epoch_deg:.5f} deg",)


def carrier_from_opm(mission: Mission, path) -> tuple[Mission, tuple]:
    """``mission`` with the carrier's elements and the epoch taken from the OPM at ``path``.

    The OPM state is osculating: its mean elements become the mission's carrier elements at the
    OPM's epoch (:func:`carrier_from_state`), after its rotation from the OPM's frame into the
    inertial one (:func:`safesep.io.formats.frames.to_inertial`). The OPM's maneuvers are not used (the
    carrier's burn is the design's); a note says so.
    """
    from .opm import read_opm_text

    data = read_user_bytes(path, "OPM", ccsds.OpmError)
    state = read_opm_text(user_text(data, path, "OPM", ccsds.OpmError), str(path))
    r, v = to_inertial(state.ref_frame, state.r_m, state.v_m_s, state.epoch_tai_s, state.ref_frame_epoch_tai_s)
    note = [f"carrier from OPM {Path(path).name} (SHA-256 {hashlib.sha256(data).hexdigest()}, epoch "
            f"{tai_s_to_utc_iso(state.epoch_tai_s)} UTC): its osculating state converted to mean elements "
            "(safesep.dynamics.meanelements)"]
    rotated = frame_text(state.ref_frame)
    note += [f"carrier OPM: state in {rotated}"] if rotated else []
    if state.maneuvers:
        note.append(f"carrier OPM: its {len(state.maneuvers)} maneuver block(s) not used (only its state is; the "
                    "carrier's burn is the design's)")
    return carrier_from_state(mission, r, v, source=str(path), what="OPM", error=ccsds.OpmError,
                              note=tuple(note), epoch_tai_s=state.epoch_tai_s, name=state.object_name,
                              object_id=state.object_id)


def _from_elements(mission, elements, source, error, keep):
    from . import tle  # here and below: sgp4 and skyfield are imported only for a TLE or OMM

    r, v = tle.gcrs_state(elements, utc_iso_to_tai_s(mission.epoch))
    sgp4, frames = tle.model_text()
    note = (f"carrier from the {elements.source} of {elements.epoch_utc} UTC: {sgp4} to the mission epoch "
            f"{mission.epoch} UTC", f"carrier {elements.kind}: {frames}, its osculating state converted to mean "
            "elements (safesep.dynamics.meanelements)", f"carrier {elements.kind}: SHA-256 {elements.sha256}")
    return carrier_from_state(mission, r, v, source=source, what=elements.kind, error=error, note=note,
                              name=elements.name, object_id=elements.object_id, keep=keep)


def _tle(mission, lines, source="carrier_tle", name=None):
    from . import tle

    elements = tle.tle_elements(lines, source, name)
    return _from_elements(mission, elements, source, tle.TleError, {"carrier_tle": [x.rstrip() for x in lines]}) + (
        elements,)


def _omm(mission, path):
    from . import omm

    elements = omm.read_omm(path)
    return _from_elements(mission, elements, str(path), omm.OmmError, {"carrier_omm": str(path)}) + (elements,)


def carrier_from_tle(mission: Mission, lines, source="carrier_tle", name=None) -> tuple[Mission, tuple]:
    """``mission`` with the carrier's mean elements from the TLE ``lines`` = [line1, line2], propagated
    with SGP4 to the mission's epoch (which stays) and rotated from TEME to GCRS (:mod:`safesep.io.formats.tle`);
    the mission keeps the lines as its ``carrier_tle`` (the report's inputs show them);
    ``name``: the carrier's (a three-line TLE's title line), else the mission's stays."""
    return _tle(mission, lines, source, name)[:2]


def carrier_from_omm(mission: Mission, path) -> tuple[Mission, tuple]:
    """``mission`` with the carrier's mean elements from the OMM (KVN, XML or CelesTrak's CSV) at ``path``, as
    :func:`carrier_from_tle` (the OMM's OBJECT_NAME and OBJECT_ID name the carrier)."""
    return _omm(mission, path)[:2]


def _relative(path, mission_path):
    p = Path(path)
    return Path(mission_path).parent / p if not p.is_absolute() and mission_path is not None else p


def resolve_carrier(mission: Mission, mission_path=None, carrier_opm=None, carrier_tle=None,
                    carrier_omm=None) -> tuple[Mission, tuple]:
    """The mission with its carrier from a command-line file (``carrier_opm``, ``carrier_omm`` paths,
    ``carrier_tle`` a file holding the two lines), which replaces the mission's carrier source key, or
    else from its ``carrier_opm``, ``carrier_tle`` or ``carrier_omm`` key (files relative to the
    mission file's folder); unchanged (and no notes) when none is given."""
    return resolve_carrier_elements(mission, mission_path, carrier_opm, carrier_tle, carrier_omm)[:2]


def resolve_carrier_elements(mission: Mission, mission_path=None, carrier_opm=None, carrier_tle=None,
                             carrier_omm=None):
    """``(mission, notes, elements)``: :func:`resolve_carrier` and the SGP4 element set of a TLE or OMM
    carrier (:class:`safesep.io.formats.tle.ElementSet`; None for an OPM or none), whose epoch bounds the
    release (:func:`check_release_epoch`)."""
    given = [(k, v) for k, v in (("--carrier-opm", carrier_opm), ("--carrier-tle", carrier_tle),
                                 ("--carrier-omm", carrier_omm)) if v is not None]
    if len(given) > 1:
        raise InputError(given[1][0], str(given[1][1]), "-", f"left out with {given[0][0]} (the carrier's orbit "
                         "comes from one source)")
    if given and given[0][0] != "--carrier-opm" and mission.carrier_opm is not None:
        # a mission file with carrier_opm need not give its epoch, and a TLE or OMM is propagated to it
        raise InputError(given[0][0], str(given[0][1]), "-", "left out with the mission's carrier_opm (its OPM "
                         "gives the epoch; a TLE or OMM needs the mission's own epoch)")
    if carrier_opm is not None:
        return carrier_from_opm(mission, carrier_opm) + (None,)
    if carrier_tle is not None:
        from . import tle

        lines, name = tle.read_tle_file(carrier_tle)
        return _tle(mission, lines, str(carrier_tle), name)
    if carrier_omm is not None:
        return _omm(mission, carrier_omm)
    if mission.carrier_opm is not None:
        return carrier_from_opm(mission, _relative(mission.carrier_opm, mission_path)) + (None,)
    if mission.carrier_tle is not None:
        return _tle(mission, mission.carrier_tle)
    if mission.carrier_omm is not None:
        return _omm(mission, _relative(mission.carrier_omm, mission_path))
    return mission, (), None


def check_release_epoch(mission: Mission, elements=None):
    """An :class:`InputError` naming ``deployer.release_revolution`` (or the ``epoch``, for a release in
    the first revolution) when the mission's window, from the epoch to E24 after burn 2, reaches
    past the leap-second table (its UTC epochs could not be written), or when the release is more
    than :data:`safesep.io.formats.tle.MAX_TLE_AGE_DAYS` from the epoch of the carrier's TLE or OMM
    ``elements`` (SGP4's elements say little about the orbit beyond). Returns nothing."""
    from ...dynamics.propagation import carrier_mean_u_rate_rad_s, carrier_release_time_s

    rev = mission.deployer.release_revolution
    field, value = ("deployer.release_revolution", rev) if rev > 0 else ("epoch", mission.epoch)
    epoch = utc_iso_to_tai_s(mission.epoch)
    t_release = carrier_release_time_s(mission)
    t_end = t_release + (mission.aim.k or 1) * math.pi / carrier_mean_u_rate_rad_s(mission) + \
        3600.0 * mission.montecarlo.e24_hours
    end_utc = tai_s_to_utc_iso(epoch + t_end, 3)
    try:
        utc_iso_to_tai_s(end_utc)
    except InputError as exc:
        raise InputError(field, value, "-", f"a mission that ends {exc.allowed}: its E24 is {end_utc} UTC, "
                         f"{t_end / 86400.0:.4g} days after the epoch") from None
    if elements is not None:
        age_days = (epoch + t_release - elements.epoch_tai_s) / 86400.0
        from .tle import MAX_TLE_AGE_DAYS

        if not abs(age_days) <= MAX_TLE_AGE_DAYS:
            raise InputError(field, value, "-", f"a release within {MAX_TLE_AGE_DAYS:g} days of the carrier "
                             f"{elements.kind}'s epoch {elements.epoch_utc[:23]} UTC (SGP4 is a model for days); the "
                             f"release, {tai_s_to_utc_iso(epoch + t_release, 3)} UTC, is {abs(age_days):.4g} days "
                             f"{'after' if age_days > 0 else 'before'} it")
