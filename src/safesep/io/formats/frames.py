"""The reference frames a carrier state may be given in (a CCSDS OPM's ``REF_FRAME``), and the
rotation of such a state into safesep's inertial frame.

safesep's inertial frame is EME2000/GCRF, treated as one (:data:`INERTIAL_FRAMES`; they differ by
a constant frame bias of 23 mas, 0.8 m at 7000 km). A state in one of the other frames of
:data:`ROTATED_FRAMES` is rotated into GCRS by skyfield (offline, its built-in time scale and
Earth orientation: IAU 2006 precession, IAU 2000A nutation, UT1 from its bundled IERS table, no
polar motion, as :mod:`safesep.dynamics.contacts` uses them): the true and the mean equator and
equinox of date (``TOD``, ``MOD``), SGP4's ``TEME``, the Earth-fixed frames without polar motion
(``GTOD``, ``TDR``) and with the crust's axes (every ``ITRF`` realisation, taken as the ITRS:
realisations differ by centimetres; the polar motion left out, at most about 0.5 arcsec, moves
the carrier by at most 15 m). An Earth-fixed velocity gets the Earth's rotation added, an of-date
one the slow rotation of its frame (as Orekit's transformations do); an of-date frame is taken at
``REF_FRAME_EPOCH`` when a file gives one other than the state's epoch (the frame frozen there,
inertial), else at the state's epoch. ``tests/test_probe3.py`` checks every rotation against Orekit.

>>> import numpy as np
>>> r, v = to_inertial("EME2000", np.array([7e6, 0.0, 0.0]), np.array([0.0, 7.5e3, 0.0]), 8e8)
>>> r.tolist(), frame_text("EME2000")
([7000000.0, 0.0, 0.0], None)
>>> canonical_frame("ITRF-97"), canonical_frame("J2000"), canonical_frame("ZZRF")
('ITRF', 'EME2000', None)
"""

from __future__ import annotations

import re

import numpy as np

__all__ = ["INERTIAL_FRAMES", "ROTATED_FRAMES", "LOCAL_FRAMES", "canonical_frame", "to_inertial", "frame_text"]

#: Frames taken as safesep's inertial frame as they are (no rotation); "J2000" is EME2000's older name.
INERTIAL_FRAMES = ("EME2000", "GCRF", "ICRF")
#: Frames rotated into GCRS (see the module's text); every ITRF realisation (ITRF2000, ITRF-97,
#: ITRF1993, ...) reads as "ITRF".
ROTATED_FRAMES = ("TOD", "MOD", "TEME", "GTOD", "TDR", "ITRF")
#: Frames of a maneuver's components relative to the orbit (CCSDS 502.0-B-3 Annex A: RTN, alias RSW, RIC).
LOCAL_FRAMES = ("RTN", "RSW", "RIC")

_ALIASES = {"J2000": "EME2000", "EME2000": "EME2000", "GCRF": "GCRF", "ICRF": "ICRF", "TOD": "TOD", "MOD": "MOD",
            "TEME": "TEME", "GTOD": "GTOD", "TDR": "TDR", "ITRF": "ITRF"}
#: ITRF realisations as CCSDS (SANA) and other tools write them: ITRF2000, ITRF-97, ITRF1993, ITRF_2014, ...
_ITRF = re.compile(r"ITRF[-_]?(?:[0-9]{2}|[0-9]{4})?")
_EARTH_FIXED = ("GTOD", "TDR", "ITRF")
#: Half the interval [s] of the central difference of an of-date frame's rotation.
_HALF_S = 30.0


def canonical_frame(name):
    """The frame ``name`` reads as (an entry of :data:`INERTIAL_FRAMES` or :data:`ROTATED_FRAMES`),
    or None for a frame safesep cannot use for a carrier state."""
    key = str(name).strip().upper()
    if _ITRF.fullmatch(key):
        return "ITRF"
    return _ALIASES.get(key)


def _skyfield_frame(frame):
    from skyfield import framelib
    from skyfield.sgp4lib import TEME

    return {"TOD": framelib.true_equator_and_equinox_of_date, "MOD": framelib.mean_equator_and_equinox_of_date,
            "TEME": TEME, "GTOD": framelib.tirs, "TDR": framelib.tirs, "ITRF": framelib.itrs}[frame]


def to_inertial(frame, r_m, v_m_s, epoch_tai_s, frame_epoch_tai_s=None):
    """``(r_m (3,), v_m_s (3,))`` in safesep's inertial frame of a state ``r_m`` [m], ``v_m_s`` [m/s]
    given in ``frame`` (a name :func:`canonical_frame` reads) at ``epoch_tai_s`` [s of TAI since
    2000-01-01 TAI]; ``frame_epoch_tai_s``: the of-date frame's own epoch (``REF_FRAME_EPOCH``), if
    given. A ValueError for a frame that is not of :data:`INERTIAL_FRAMES` or :data:`ROTATED_FRAMES`."""
    kind = canonical_frame(frame)
    r, v = np.asarray(r_m, dtype=float), np.asarray(v_m_s, dtype=float)
    if kind in INERTIAL_FRAMES:
        return r.copy(), v.copy()
    if kind not in ROTATED_FRAMES:
        raise ValueError(f"frame {frame!r}: not one of {', '.join(INERTIAL_FRAMES + ROTATED_FRAMES)}")
    from skyfield.constants import AU_M, DAY_S
    from skyfield.positionlib import ICRF
    from skyfield.units import Distance, Velocity

    from ...dynamics.contacts import skyfield_time

    frame = _skyfield_frame(kind)
    if kind in _EARTH_FIXED:  # skyfield adds the Earth's rotation to the velocity
        pos = ICRF.from_time_and_frame_vectors(skyfield_time(epoch_tai_s), frame, Distance(au=r / AU_M),
                                               Velocity(au_per_d=v * (DAY_S / AU_M)))
        return np.asarray(pos.position.m, dtype=float), np.asarray(pos.velocity.m_per_s, dtype=float)
    if frame_epoch_tai_s is not None and frame_epoch_tai_s != epoch_tai_s:  # frozen at REF_FRAME_EPOCH: inertial
        rot = frame.rotation_at(skyfield_time(frame_epoch_tai_s))
        return rot.T @ r, rot.T @ v
    # of date: r_gcrs = R(t)^T r, v_gcrs = R^T v + (dR/dt)^T r, the slow rate of precession and
    # nutation (about 1e-11 rad/s) by a central difference over a minute
    rot, before, after = (frame.rotation_at(skyfield_time(epoch_tai_s + dt)) for dt in (0.0, -_HALF_S, _HALF_S))
    return rot.T @ r, rot.T @ v + ((after - before) / (2.0 * _HALF_S)).T @ r


def frame_text(frame):
    """How a state in ``frame`` was made inertial, for the notes (None for an inertial frame)."""
    kind = canonical_frame(frame)
    if kind in INERTIAL_FRAMES or kind is None:
        return None
    from skyfield import VERSION

    how = ("Earth-fixed, with the Earth's rotation; UT1 from skyfield's bundled IERS table, no polar motion"
           if kind in _EARTH_FIXED else "true equator, mean equinox of date, as SGP4's" if kind == "TEME"
           else "the frame of date; IAU 2006 precession, IAU 2000A nutation")
    return f"{frame} rotated to GCRS by skyfield {'.'.join(str(x) for x in VERSION)} ({how})"
