"""The release plan as flown: epochs, states and maneuvers, written as CCSDS OPM and OEM files.

From the mission epoch (UTC) and the carrier's mean elements there (or an OPM of its state)
follow the release epoch (the first time the carrier's mean argument of latitude reaches u1
at or after the epoch), the epoch of burn 2 (k half revolutions later) and E24 (24 h after
burn 2). ``carrier.opm`` holds the carrier at release with burn 2 as its maneuver,
``deployed.opm`` the deployed satellite just after the deployer impulse (its state holds it:
no maneuver block), ``nominal.oem`` both bodies' nominal ephemerides from release to E24. With
the mission's operations plan (issue 33, :mod:`safesep.operations.plan`) ``carrier.opm`` also
holds every planned burn (the third maneuver and each formation-keeping maneuver, two burns
each, one maneuver block per burn) and ``nominal.oem`` runs to the plan's end, the carrier's
ephemeris split at every burn.

The mission's carrier elements are mean elements (:mod:`safesep.dynamics.meanelements`); states, epochs
and ephemerides come from the numerical propagator :mod:`safesep.dynamics.propagation` with the
mission's force model, burn 2 when the carrier's mean argument of latitude reaches u2 (SPEC).
COMMENT lines in every file name the model (:data:`MODEL_NOTES`).

>>> plan = release_plan(default_mission())
>>> round(plan.t2_s, 3), plan.burn2_epoch_utc[:10]
(8554.381, '2026-01-01')
"""

from __future__ import annotations

import errno
import math
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..constants import DEG_RAD, STANDARD_GRAVITY_M_S2
from ..mission.design import Design, design_separation, carrier_orbit
from .document import mission_sha256
from ..errors import InputError, OutputError
from ..mission.schema import Mission
from ..mission.files import default_mission
from ..status import describe
from ..physics.timescales import utc_iso_to_tai_s, tai_s_to_utc_iso
from .formats import ccsds
from .formats.carrier import carrier_from_opm, resolve_carrier, mean_j2 as _j2
from .ephemeris import nominal_segments, with_operations

__all__ = ["ReleasePlan", "release_plan", "release_epoch_tai_s", "write_oem", "with_operations", "rocket_delta_mass_kg",
           "nominal_segments", "write_ccsds", "ccsds_texts",
           "carrier_from_opm", "carrier_epoch_state", "resolve_carrier", "mission_sha256", "propagator",
           "CCSDS_FILES", "MODEL_NOTES"]

#: The files written, by stem (each ``.opm``/``.oem``; ``.xml`` added with ``xml=True``).
CCSDS_FILES = ("carrier.opm", "deployed.opm", "nominal.oem")


def rocket_delta_mass_kg(mass_kg, dv_m_s, isp_s):
    """Propellant used [kg, positive] by an impulse |dv| [m/s] (Tsiolkovsky's rocket equation,
    m1 = m0 exp(-|dv| / (Isp g0))).

    >>> round(float(rocket_delta_mass_kg(140.0, 1.34, 220.0)), 6)
    0.086927
    """
    return mass_kg * -np.expm1(-np.abs(dv_m_s) / (isp_s * STANDARD_GRAVITY_M_S2))


def propagator(mission: Mission | None = None):
    """``(propagate_release, forces, label)``: safesep's numerical propagator with the mission's force
    model (:func:`safesep.dynamics.propagation.force_model`: [dynamics] and [drag]) and a label for the files."""
    from ..dynamics.propagation import force_model, propagate_release

    mission = default_mission() if mission is None else mission
    forces = force_model(mission)
    gravity = "point mass" if forces.zonal_degree == 0 else f"point mass + J2..J{forces.zonal_degree}".replace(
        "J2..J2", "J2")
    if not forces.drag:
        drag = "no drag"
    else:
        average = " (the NRLMSIS 2.1 orbit average)" if mission.drag.model == "nrlmsis" else ""
        density = (f"rho = {forces.rho_ref_kg_m3:g} kg/m^3 constant{average}" if not forces.exponential else
                   f"rho = {forces.rho_ref_kg_m3:g} kg/m^3 at {forces.h_ref_m:g} m, scale height "
                   f"{forces.scale_height_m:g} m")
        drag = (f"drag {density}, atmosphere {'rotating' if forces.rotating_atmosphere else 'not rotating'}, "
                f"B carrier = {forces.b_carrier_m2_kg:.6g} m^2/kg, B deployed = {forces.b_deployed_m2_kg:.6g} m^2/kg")
    return propagate_release, forces, f"ephemerides: safesep.dynamics.propagation, {gravity}, {drag}, constant masses"


@dataclass(frozen=True)
class ReleasePlan:
    """Epochs (seconds of TAI since 2000-01-01T00:00:00 TAI, and UTC text), states [m, m/s], maneuvers [m/s]."""

    mission: Mission
    design: Design
    epoch_tai_s: float
    release_tai_s: float
    t2_s: float
    t_e24_s: float
    r0_carrier_m: np.ndarray
    v0_carrier_m_s: np.ndarray
    dv1_rtn_m_s: np.ndarray
    dv2_carrier_rtn_m_s: np.ndarray
    burn2_delta_mass_kg: float | None
    notes: tuple = field(default=())
    maneuvers: tuple = field(default=())  # the operations plan's carrier burns after burn 2: (t_s, dv (3,), label)
    t_end_s: float | None = None  # the operations plan's end [s after the release]; None: E24

    @property
    def t_last_s(self):
        """The end of the ephemerides [s after the release]: the operations plan's end, else E24."""
        return self.t_e24_s if self.t_end_s is None else self.t_end_s

    @property
    def release_epoch_utc(self):
        return tai_s_to_utc_iso(self.release_tai_s)

    @property
    def burn2_epoch_utc(self):
        return tai_s_to_utc_iso(self.release_tai_s + self.t2_s)

    @property
    def e24_epoch_utc(self):
        return tai_s_to_utc_iso(self.release_tai_s + self.t_e24_s)


#: How the plan is made, said in every file (COMMENT lines).
MODEL_NOTES = (
    "carrier elements of the mission are MEAN elements (first-order J2, safesep.dynamics.meanelements); states are osculating",
    "release: the mission's mean elements, advanced from the epoch at their J2 secular rates, reach u1 (the state "
    "at release has them); burn 2 when the mean argument of latitude reaches u2 = u1 + k pi (numerical propagation)",
)


#: An epoch this close to u1 [rad] is the release itself: 1e-9 rad is 7 mm along a LEO orbit, 1 microsecond
#: of motion, the files' resolution (the mean-element round trip of an OPM written at the release leaves ~1e-10 rad).
AT_U1_RAD = 1e-9


def _microsecond(t_s):
    return round(t_s * 1e6) / 1e6


def carrier_epoch_state(mission: Mission):
    """The carrier's osculating ECI state ``(3,)``, ``(3,)`` [m, m/s] at the mission epoch, from its
    mean elements there (mean argument of latitude ``u_epoch_deg``)."""
    from ..dynamics.meanelements import cartesian_from_mean_elements
    from ..dynamics.propagation import force_model

    c = mission.carrier
    orbit = carrier_orbit(mission)
    argp = c.argp_deg * DEG_RAD
    kep = np.array([orbit.a_m, c.eccentricity, orbit.inclination_rad, orbit.raan_rad, argp,
                    (c.u_epoch_deg * DEG_RAD - argp) % (2 * math.pi)])
    return cartesian_from_mean_elements(kep, _j2(force_model(mission)))


def _time_of_u(r, v, du_rad, forces, what, value, unit):
    """Time [s] for the carrier's mean argument of latitude to advance by ``du_rad``; an
    :class:`InputError` naming the user's field ``what`` = ``value`` [``unit``] if the propagation fails."""
    from ..dynamics.propagation import find_time_of_argument_of_latitude

    t, st = find_time_of_argument_of_latitude(r[:, None], v[:, None], np.array([du_rad]), forces, kind="mean")
    if st[0] != 0:
        raise InputError(what, value, unit, "reached by the carrier's mean argument of latitude "
                         f"(the carrier's propagation from the epoch failed: {describe(st[0])})")
    return float(t[0])


def _release_offset(mission, u1_rad, forces):
    """``(dt, exact)``: the time [s] from the mission epoch to the release, to the microsecond (the
    files' resolution), and the unrounded time (None where the epoch is at u1 in revolution 0: the
    release is the epoch). One nominal (validate's too): the mean elements at the epoch, advanced at
    their J2 secular rates to where the mean u is u1, plus ``release_revolution`` revolutions."""
    from ..dynamics.propagation import carrier_release_time_s

    du1 = (u1_rad - mission.carrier.u_epoch_deg * DEG_RAD) % (2.0 * math.pi)
    if min(du1, 2.0 * math.pi - du1) < AT_U1_RAD and mission.deployer.release_revolution == 0:
        return 0.0, None
    exact = carrier_release_time_s(mission, forces)
    return _microsecond(exact), exact


def release_epoch_tai_s(mission: Mission) -> float:
    """The release epoch [s TAI since J2000 TAI] of ``mission`` (u1 resolved), as ``export`` writes
    it: the mission epoch plus :func:`_release_offset` (``release_revolution`` included).

    >>> from safesep.physics.timescales import tai_s_to_utc_iso
    >>> tai_s_to_utc_iso(release_epoch_tai_s(default_mission()))[:19]
    '2026-01-01T00:23:14'
    """
    from ..dynamics.propagation import force_model
    from ..mission.stations import u1_deg_of

    dt, _ = _release_offset(mission, u1_deg_of(mission) * DEG_RAD, force_model(mission))
    return utc_iso_to_tai_s(mission.epoch) + dt


def write_oem(path, segments, mission: Mission, comments=(), *, force=False, xml=False, option="--oem",
              creation_tai_s=None):
    """Write the CCSDS OEM of ``segments`` (:class:`safesep.io.formats.ccsds.OemSegmentData`, e.g. every body
    of a release campaign) to the file ``path``, the mission's ORIGINATOR, ``comments`` after the
    writer's line: whole or not at all, a file that exists only with ``force``
    (:func:`safesep.io.outdir.write_output_file`). Returns the path."""
    from .. import __version__
    from .outdir import write_output_file

    creation_tai_s = _now_tai_s() if creation_tai_s is None else creation_tai_s
    head = (f"written by safesep {__version__} (safe satellite release, Wermuth, Gaias, D'Amico 2015)",
            f"mission: {mission.name}") + tuple(comments)
    text = ccsds.oem_text(list(segments), mission.ccsds.originator, creation_tai_s, head, xml)
    return write_output_file(option, path, text if text.endswith("\n") else text + "\n", force)


def release_plan(mission: Mission | None = None, design: Design | None = None, notes=()) -> ReleasePlan:
    """Release epoch, carrier state at release, the two impulses and the epochs of burn 2 and E24.

    The carrier's mean elements at the epoch, advanced at their J2 secular rates, reach u1 at the
    release (:func:`safesep.dynamics.propagation.carrier_release_time_s`), where the carrier's state has
    those mean elements (the same start as ``validate``); burn 2 is the time its mean argument of
    latitude has advanced by k pi more, found on the numerical propagation (the mission's force
    model). Epochs are rounded to
    the microsecond (the files' resolution).
    """
    from ..dynamics.propagation import carrier_initial_state, force_model

    mission = default_mission() if mission is None else mission
    design = design_separation(mission) if design is None else design
    c = mission.carrier
    forces = force_model(mission)
    epoch = utc_iso_to_tai_s(mission.epoch)
    dt, exact = _release_offset(mission, design.u1_rad, forces)
    if exact is None:  # the epoch is at u1 (e.g. an OPM written at the release)
        r0, v0 = carrier_epoch_state(mission)
    else:  # the state at release has the mean elements there
        r0, v0 = carrier_initial_state(mission, forces, t_s=None if dt == exact else dt)
    release = epoch + dt
    t2 = _microsecond(_time_of_u(r0, v0, design.k * math.pi, forces, "aim.k", design.k, "-"))
    t_e24 = t2 + mission.montecarlo.e24_hours * 3600.0
    # Burn 2 as commanded by the carrier: the negative of the relative-equivalent dv2, its tangential
    # component reduced in magnitude by |p| (Eq. 19 with the mission's p).
    dv2_c = np.array(design.carrier_burn_rtn_m_s(mission.montecarlo.p_m_s))
    dm = None if c.isp_s is None else float(rocket_delta_mass_kg(c.mass_kg, np.linalg.norm(dv2_c), c.isp_s))
    return ReleasePlan(mission, design, epoch, release, t2, t_e24, r0, v0, np.array(design.dv1_rtn_m_s), dv2_c, dm,
                       MODEL_NOTES + tuple(notes))


def _comments(plan: ReleasePlan, sha256, label):
    from .. import __version__

    return (f"written by safesep {__version__} (safe satellite release, Wermuth, Gaias, D'Amico 2015)",
            f"mission: {plan.mission.name}",
            f"mission file SHA-256: {sha256}",
            label) + plan.notes


def _write_all(out: Path, texts: dict, force: bool) -> list:
    """Write ``texts`` ({file name: text}) into ``out`` as one step: every file is first written
    into a hidden partial folder inside ``out`` (``.export.PID.XXXX.partial``), and only when all
    are there are they renamed into place; on any failure (a full disk) the partial folder and a
    folder this call made are removed: nothing is left behind (as ``run``'s report folder,
    :mod:`safesep.io.outdir`)."""
    made = []
    p = out
    while not p.exists():
        made.append(p)
        p = p.parent
    partial = None
    try:
        for d in reversed(made):
            d.mkdir()
        partial = Path(tempfile.mkdtemp(prefix=f".export.{os.getpid()}.", suffix=".partial", dir=out))
        umask = os.umask(0)
        os.umask(umask)
        for name, text in texts.items():
            with open(partial / name, "w", encoding="utf-8") as f:
                f.write(text if text.endswith("\n") else text + "\n")
            os.chmod(partial / name, 0o666 & ~umask)  # as an ordinary new file
        paths = []
        for name in texts:  # renames in one folder: no space needed, nothing half-written
            if (out / name).exists() and not force:
                raise InputError("--output", str(out / name), "-", "a file that does not exist yet (use --force "
                                 "to replace it)")
            os.replace(partial / name, out / name)
            paths.append(out / name)
        partial.rmdir()
        return paths
    except BaseException as exc:
        if partial is not None:
            shutil.rmtree(partial, ignore_errors=True)
        for d in made:  # innermost first, only if still empty: never a user's file
            try:
                d.rmdir()
            except OSError:
                break
        if isinstance(exc, OSError):
            full = exc.errno in (errno.ENOSPC, errno.EDQUOT)
            raise OutputError(f"--output = {str(out)!r}: " + ("no space left on the device while writing the CCSDS "
                              f"files ({exc.strerror}); nothing was kept" if full else
                              f"cannot write the CCSDS files there ({exc.strerror}); nothing was kept")) from None
        raise


def ccsds_texts(plan: ReleasePlan, sha256: str, xml=False, creation_tai_s=None, forces=None, label=None,
                operations=None):
    """``{file name: text}`` of the three messages (KVN, or XML with ``xml=True``); ``operations``: an
    operations plan whose burns and end the files also hold (:func:`with_operations`)."""
    plan = with_operations(plan, operations)
    if forces is None or label is None:
        _, forces, label = propagator(plan.mission)
    if creation_tai_s is None:
        creation_tai_s = _now_tai_s()
    m = plan.mission
    comments = _comments(plan, sha256, label)
    t0 = plan.release_tai_s
    carrier = m.carrier
    burn_notes = ("burn 2, commanded by the carrier: -(relative dv2 of Eq. 17) with |p| = "
                  f"{m.montecarlo.p_m_s:g} m/s (Eq. 19)",)
    if plan.burn2_delta_mass_kg is None:
        burn_notes += ("MAN_DELTA_MASS 0: the mission gives no Isp (carrier.isp_s)",)
    burn = ccsds.Maneuver(t0 + plan.t2_s, tuple(plan.dv2_carrier_rtn_m_s), 0.0, plan.burn2_delta_mass_kg, burn_notes)
    planned = tuple(ccsds.Maneuver(t0 + t, tuple(float(x) for x in dv), 0.0, None if carrier.isp_s is None else
                                   float(rocket_delta_mass_kg(carrier.mass_kg, np.linalg.norm(dv), carrier.isp_s)),
                                   (f"{what} (operations plan, safesep plan)",)) for t, dv, what in plan.maneuvers)
    c_state = ccsds.OpmState(carrier.name, carrier.object_id, t0, plan.r0_carrier_m, plan.v0_carrier_m_s,
                             mass_kg=carrier.mass_kg, drag_area_m2=carrier.area_m2,
                             drag_coeff=carrier.drag_coefficient, maneuvers=(burn,) + planned,
                             comments=("carrier at release (the deployer impulse at this epoch)",))
    from ..dynamics.propagation import rtn_to_inertial

    v_dep = plan.v0_carrier_m_s + rtn_to_inertial(plan.dv1_rtn_m_s, plan.r0_carrier_m, plan.v0_carrier_m_s)
    dep = m.deployed
    # No maneuver block: the state already holds the deployer impulse (a reader that applies
    # OPM maneuvers would apply it twice); a COMMENT gives it.
    dv1 = ", ".join(f"{x:+.9f}" for x in plan.dv1_rtn_m_s)
    d_state = ccsds.OpmState(dep.name, dep.object_id, t0, plan.r0_carrier_m, v_dep, mass_kg=dep.mass_kg,
                             drag_area_m2=dep.area_m2, drag_coeff=dep.drag_coefficient, maneuvers=(),
                             comments=("deployed satellite just after the deployer impulse",
                                       f"deployer impulse dv1 of Eq. (17), RTN of the carrier: ({dv1}) m/s at this "
                                       "epoch, already included in the state vector (no maneuver block)"))
    segs = []
    names = ["release"] + ["burn 2"] + [what for _, _, what in plan.maneuvers]
    end = "E24" if plan.t_end_s is None else "the end of the operations plan"
    for body, t, r, v in nominal_segments(plan, forces=forces):
        obj = carrier if body == "carrier" else dep
        k = len(segs)
        if body == "carrier":
            text = (f"{names[k]}{' (state after the burn)' if k else ''} to "
                    f"{names[k + 1] + ' (state before the burn)' if k + 1 < len(names) else end}")
        else:
            text = f"release (after the deployer impulse) to {end}"
        segs.append(ccsds.OemSegmentData(obj.name, obj.object_id, t0 + t, r, v, comments=(f"{body}: {text}",)))
    suffix = ".xml" if xml else ""
    o = m.ccsds.originator
    return {"carrier.opm" + suffix: ccsds.opm_text(c_state, o, creation_tai_s, comments, xml),
            "deployed.opm" + suffix: ccsds.opm_text(d_state, o, creation_tai_s, comments, xml),
            "nominal.oem" + suffix: ccsds.oem_text(segs, o, creation_tai_s, comments, xml)}


def _now_tai_s():
    import datetime as dt

    return utc_iso_to_tai_s(dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%f"))


def write_ccsds(mission: Mission, out_dir, *, xml=False, force=False, sha256=None, notes=(), creation_tai_s=None,
                design: Design | None = None, operations=None):
    """Write ``carrier.opm``, ``deployed.opm``, ``nominal.oem`` (and with ``xml`` the ``.xml`` versions)
    into ``out_dir`` (made if missing), all in one step (:func:`_write_all`: nothing is left of a failed
    write); an existing file is replaced only with ``force``, and is checked for before any computation.
    ``design``: the mission's, if already computed; ``operations``: its operations plan
    (:class:`safesep.operations.plan.OperationsPlan`), None for the mission's own when its
    ``[operations]`` is planned (made here, after the checks), False for none. Returns ``(paths
    written, the ReleasePlan)``."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("--output", str(out), "-", "a folder (a file of that name exists)")
    if mission.carrier.object_id == mission.deployed.object_id:
        raise InputError("deployed.object_id", mission.deployed.object_id, "-",
                         "different from carrier.object_id (one OEM holds both bodies, told apart by OBJECT_ID)")
    names = CCSDS_FILES + (tuple(n + ".xml" for n in CCSDS_FILES) if xml else ())
    if not force:  # before any computation
        for name in names:
            if (out / name).exists():
                raise InputError("--output", str(out / name), "-", "a file that does not exist yet (use --force "
                                 "to replace it)")
    anc = out
    while not anc.exists():
        anc = anc.parent
    if not anc.is_dir() or not os.access(anc, os.W_OK | os.X_OK):
        raise InputError("--output", str(out), "-", f"a folder that can be written ({str(anc)!r} cannot)")
    plan = release_plan(mission, design, notes=notes)
    if operations is None and mission.operations.planned:
        from ..operations.plan import operations_plan

        operations = operations_plan(mission, scenarios=False)
    sha256 = sha256 or mission_sha256(None)
    creation_tai_s = _now_tai_s() if creation_tai_s is None else creation_tai_s
    texts = dict(ccsds_texts(plan, sha256, xml=False, creation_tai_s=creation_tai_s, operations=operations))
    if xml:
        texts.update(ccsds_texts(plan, sha256, xml=True, creation_tai_s=creation_tai_s, operations=operations))
    return _write_all(out, texts, force), with_operations(plan, operations)


def scenario_burn_texts(scenarios, sha256, creation_tai_s=None):
    """``{"carrier.<scenario>.opm": text}``: for each envelope scenario (issue 30; items ``(name,
    mission, design, p_m_s, density_kg_m3)``, the scenario's mission flying its own density) the
    carrier at release with burn 2 commanded at the |p| its forecast schedules (Eq. 19): the
    burn the plan commands when that forecast comes in."""
    out = {}
    creation_tai_s = _now_tai_s() if creation_tai_s is None else creation_tai_s
    for name, mission, design, p_m_s, rho in scenarios:
        m = mission.replace(montecarlo={"p_m_s": float(p_m_s)})
        note = (f"burn 2 scheduled for the forecast of scenario '{name}' (orbit-averaged rho = {rho:.4g} kg/m^3): "
                f"|p| = {p_m_s:g} m/s",)
        plan = release_plan(m, design, notes=note)
        safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)
        out[f"carrier.{safe}.opm"] = ccsds_texts(plan, sha256, creation_tai_s=creation_tai_s)["carrier.opm"]
    return out


def write_scenario_burns(scenarios, out_dir, sha256):
    """Write :func:`scenario_burn_texts` into ``out_dir`` (the run's ``ccsds/``) in one step."""
    return _write_all(Path(out_dir), scenario_burn_texts(scenarios, sha256), force=True)
