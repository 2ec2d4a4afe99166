"""Ground contacts and the release in a contact (issue 26): `safesep windows`, `[[ground_station]]`,
`u1_deg = "contact"`.

The oracle is Orekit's ElevationDetector on Orekit's own numerical propagation (J2, the same
initial state) in GCRF, with the station on the WGS84 ellipsoid of ITRF. Orekit's ITRF needs
Earth orientation parameters and there is no orekit-data here: they are fed through a Python
``EopHistoryLoader`` from skyfield's bundled table (UT1-UTC per day, as safesep's geometry uses it;
polar motion, LOD and the nutation corrections zero, as skyfield assumes without an IERS file).
"""

import argparse
import functools
import json
import math

import numpy as np
import pytest

from safesep.cli import main
from safesep.dynamics.contactrelease import release_contact, resolve_contact_release
from safesep.dynamics.contacts import ground_contacts, mean_u_deg, skyfield_time
from safesep.dynamics.propagation import carrier_initial_state, carrier_mean_u_rate_rad_s, carrier_release_time_s
from safesep.errors import InputError
from safesep.io.invocation import command_mission
from safesep.mission.files import default_mission, load_mission
from safesep.physics.timescales import utc_iso_to_tai_s
from missionfile import write_mission

one_second = 1.0
one_millisecond = 1e-3
one_microsecond = 1e-6
a_hundredth_of_a_degree = 0.01

#: A second station, mid-latitude (DLR Neustrelitz, 53.33 N 13.07 E), with a 5 deg mask.
NEUSTRELITZ = {"name": "Neustrelitz", "latitude_deg": 53.3296, "longitude_deg": 13.0725, "altitude_m": 61.0,
               "min_elevation_deg": 5.0}


#: A southern polar station (KSAT TrollSat, Antarctica, 72.01 S 2.54 E), 5 deg mask: burn 2, 1.5
#: revolutions after a northern release, passes near the south pole.
TROLL = {"name": "Troll", "latitude_deg": -72.0117, "longitude_deg": 2.5350, "altitude_m": 1270.0,
         "min_elevation_deg": 5.0}


def _mission_with(**changes):
    m = default_mission()
    return m.replace(**changes)


@functools.lru_cache(maxsize=1)
def _two_stations_no_drag():
    """The built-in mission (Svalbard, 3 deg) plus Neustrelitz, J2 only (Orekit gets the same forces)."""
    m = default_mission()
    return m.replace(ground_station=[m.ground_station[0].model_dump(), NEUSTRELITZ], drag={"enabled": False})


@functools.lru_cache(maxsize=1)
def _contacts_one_day():
    return ground_contacts(_two_stations_no_drag(), 1.0)


# --- Orekit ----------------------------------------------------------------------------------

def _orekit_eop(ctx, epoch_tai_s, days):
    """Orekit's EOP history from skyfield's bundled UT1-UTC, one entry a day around the span."""
    from org.orekit.utils import IERSConventions

    from orekit_env import add_eop_history

    mjd0 = int(math.floor((epoch_tai_s / 86400.0) + 51544.5)) - 5
    mjds = range(mjd0, mjd0 + int(days) + 12)
    add_eop_history(ctx, mjds, [float(skyfield_time(0.0).ts.tai_jd(m + 2400000.5).dut1)  # close enough to UTC midnight
                                for m in mjds])
    return ctx.getFrames().getITRF(IERSConventions.IERS_2010, True)


def orekit_contacts(mission, days):
    """(station, start, end) [s after the epoch] of Orekit's ElevationDetector on its own J2 propagation."""
    pytest.importorskip("orekit_jpype")
    from orekit_ccsds import context, from_seconds_tai

    from safesep.constants import J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M

    ctx = context()
    from org.hipparchus.geometry.euclidean.threed import Vector3D
    from org.hipparchus.ode.nonstiff import DormandPrince853Integrator
    from org.orekit.bodies import GeodeticPoint, OneAxisEllipsoid
    from org.orekit.forces.gravity import J2OnlyPerturbation
    from org.orekit.frames import TopocentricFrame
    from org.orekit.orbits import CartesianOrbit, OrbitType
    from org.orekit.propagation import SpacecraftState
    from org.orekit.propagation.events import ElevationDetector, EventsLogger
    from org.orekit.propagation.events.handlers import ContinueOnEvent
    from org.orekit.propagation.numerical import NumericalPropagator
    from org.orekit.utils import Constants, PVCoordinates

    epoch_tai = utc_iso_to_tai_s(mission.epoch)
    itrf = _orekit_eop(ctx, epoch_tai, days)
    gcrf = ctx.getFrames().getGCRF()
    r0, v0 = carrier_initial_state(mission, t_s=0.0)
    date0 = from_seconds_tai(epoch_tai)
    orbit = CartesianOrbit(PVCoordinates(Vector3D(*map(float, r0)), Vector3D(*map(float, v0))), gcrf, date0,
                           MU_EARTH_M3_S2)
    tol = NumericalPropagator.tolerances(1e-4, orbit, OrbitType.CARTESIAN)
    prop = NumericalPropagator(DormandPrince853Integrator(1e-3, 300.0, tol[0], tol[1]))
    prop.setOrbitType(OrbitType.CARTESIAN)
    prop.setMu(MU_EARTH_M3_S2)
    prop.addForceModel(J2OnlyPerturbation(MU_EARTH_M3_S2, R_EARTH_M, J2_EARTH, gcrf))  # our z: the Earth's axis
    prop.setInitialState(SpacecraftState(orbit))
    earth = OneAxisEllipsoid(Constants.WGS84_EARTH_EQUATORIAL_RADIUS, Constants.WGS84_EARTH_FLATTENING, itrf)
    logger = EventsLogger()
    names = {}
    for gs in mission.ground_station:
        topo = TopocentricFrame(earth, GeodeticPoint(math.radians(gs.latitude_deg), math.radians(gs.longitude_deg),
                                                     gs.altitude_m), gs.name)
        det = (ElevationDetector(30.0, 1e-4, topo).withConstantElevation(math.radians(gs.min_elevation_deg))
               .withHandler(ContinueOnEvent()))
        names[gs.name] = det
        prop.addEventDetector(logger.monitorDetector(det))
    prop.propagate(date0.shiftedBy(days * 86400.0))
    events = {name: [] for name in names}
    for ev in logger.getLoggedEvents():
        name = str(ev.getEventDetector().getTopocentricFrame().getName())
        events[name].append((float(ev.getState().getDate().durationFrom(date0)), bool(ev.isIncreasing())))
    out = []
    for name, evs in events.items():
        start = None
        for t, rising in sorted(evs):
            if rising:
                start = t
            elif start is not None:
                out.append((name, start, t))
                start = None
    return sorted(out, key=lambda x: (x[1], x[0]))


def test_contacts_agree_with_orekit_elevation_detector():
    mission = _two_stations_no_drag()
    ours = _contacts_one_day()
    theirs = orekit_contacts(mission, 1.0)
    assert len(ours) == len(theirs) >= 20 and {c.station for c in ours} == {"Svalbard", "Neustrelitz"}
    worst = 0.0
    for c, (name, start, end) in zip(ours, theirs):
        assert c.station == name
        worst = max(worst, abs(c.start_s - start), abs(c.end_s - end))
        assert c.start_s < c.max_s < c.end_s and c.max_elevation_deg > mission.ground_station[0].min_elevation_deg
    print(f"largest start/end difference to Orekit: {worst * 1e3:.2f} ms over {len(ours)} contacts")
    assert worst < one_second, worst  # the tolerance (measured: see the README)


def _skyfield_elevation(mission, station, span_s):
    """skyfield's own topocentric elevation [deg] of the carrier's GCRS track (a ``VectorFunction``
    minus a ``wgs84.latlon`` station, ``.at(t).altaz()``): the oracle of safesep's Earth-fixed one."""
    from scipy.interpolate import CubicHermiteSpline
    from skyfield.api import wgs84
    from skyfield.constants import AU_M, DAY_S
    from skyfield.vectorlib import VectorFunction

    from safesep.dynamics.contacts import carrier_track

    epoch = utc_iso_to_tai_s(mission.epoch)
    t, r, v = carrier_track(mission, span_s)
    spline = CubicHermiteSpline(t, r, v, axis=1)

    class Track(VectorFunction):
        center, target, target_name = 399, -100399, "carrier"

        def _at(self, time):
            s = ((time.whole - 2451544.5) + time.tai_fraction) * DAY_S - epoch
            return spline(s) / AU_M, spline.derivative()(s) * (DAY_S / AU_M), None, None

    place = wgs84.latlon(station.latitude_deg, station.longitude_deg, elevation_m=station.altitude_m)
    return lambda t_s: (Track() - place).at(skyfield_time(epoch + np.asarray(t_s))).altaz()[0].degrees


def test_contact_times_are_roots_of_the_elevation_and_u_is_the_mean_u():
    """Start and end are where skyfield's own elevation crosses the mask (to a millisecond); the
    Earth-fixed elevation agrees with skyfield's altaz; u_start is the design's mean argument of
    latitude at that time."""
    from safesep.dynamics.contacts import EarthFixedTrack, _station, carrier_track, elevation_deg

    mission = _two_stations_no_drag()
    c = _contacts_one_day()[0]
    gs = next(g for g in mission.ground_station if g.name == c.station)
    elevation = _skyfield_elevation(mission, gs, 86400.0)
    for t, sign in ((c.start_s, 1.0), (c.end_s, -1.0)):
        before, after = elevation(np.array([t - one_millisecond, t + one_millisecond]))
        assert sign * (before - gs.min_elevation_deg) <= 0.0 <= sign * (after - gs.min_elevation_deg)
    track = EarthFixedTrack(*carrier_track(mission, 86400.0), utc_iso_to_tai_s(mission.epoch))
    station_m, up = _station(gs)
    t = np.linspace(c.start_s - 600.0, c.end_s + 600.0, 301)
    ours = elevation_deg(track.at(t), station_m[:, None], up[:, None])
    assert np.max(np.abs(ours - elevation(t))) < 1e-6  # degrees: centimetres at the range of a pass
    assert c.u_start_deg == pytest.approx(mean_u_deg(mission, c.start_s), abs=1e-12)
    assert c.duration_s == c.end_s - c.start_s


def test_windows_json_keys_and_text(capsys):
    code = main(["windows", "--days", "0.25", "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    d = json.loads(out)
    assert d["days"] == 0.25 and [s["name"] for s in d["stations"]] == ["Svalbard"]
    assert d["contacts"]
    for c in d["contacts"]:
        assert {"station", "start", "end", "max_elevation_deg", "u_start_deg", "u_end_deg", "duration_s",
                "max_elevation_time"} <= set(c)
        assert c["start"] < c["max_elevation_time"] < c["end"] and c["start"].startswith("2026-01-01T")
    first = d["contacts"][0]
    # The built-in mission's station reproduces the paper's choice: its first contact begins near u = 88 deg.
    assert 85.0 < first["u_start_deg"] < 88.0 < first["u_end_deg"]
    code = main(["windows", "--days", "0.25"])
    out, _ = capsys.readouterr()
    assert code == 0 and "Svalbard  " + first["start"] in out


@pytest.mark.parametrize("days", ["0", "-1", "31", "nan"])
def test_bad_days_is_one_line_with_unit_and_range(capsys, days):
    code = main(["windows", "--days", days])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.startswith("safesep: error: --days = ") and err.endswith(" d: must be in (0, 30] d\n")
    assert err.count("\n") == 1


def test_u1_contact_releases_inside_the_contact_with_the_margin(tmp_path):
    path = write_mission(tmp_path / "m.toml", '[deployer]\nu1_deg = "contact"\n')
    mission, notes = command_mission(argparse.Namespace(mission=str(path), command="design"))
    built_in = default_mission()
    margin = built_in.contact.release_margin_s
    c = ground_contacts(built_in, 0.25)[0]
    t1 = carrier_release_time_s(mission)
    assert t1 == pytest.approx(c.start_s + margin, abs=one_microsecond)
    assert c.start_s + margin <= t1 <= c.end_s - margin
    # The example's margin reproduces the paper's u1 = 88 deg (a contact beginning at 86.3 deg).
    assert mission.deployer.u1_deg == pytest.approx(88.0, abs=a_hundredth_of_a_degree)
    assert mission.deployer.release_revolution == 0
    assert len(notes) == 1 and "Svalbard" in notes[0] and c.start in notes[0]


def test_a_later_contact_sets_the_revolution_and_every_command_agrees(tmp_path, capsys):
    """A margin the first contact cannot hold: the release goes to a later revolution, and the
    release time of carrier_release_time_s (design, validate, export) is that contact's."""
    m = _mission_with(deployer={"u1_deg": "contact"}, contact={"release_margin_s": 200.0})
    resolved, _ = resolve_contact_release(m)
    contacts = ground_contacts(default_mission(), 1.0)
    first_fit = next(c for c in contacts if c.duration_s >= 400.0)
    t1 = carrier_release_time_s(resolved)
    assert resolved.deployer.release_revolution >= 1
    # (the resolution searched a quarter day: its roots, refined to 1 ms, are those of another grid)
    assert t1 == pytest.approx(first_fit.start_s + 200.0, abs=one_millisecond)
    assert mean_u_deg(resolved, t1) == pytest.approx(resolved.deployer.u1_deg, abs=1e-9)
    path = write_mission(tmp_path / "m.toml", '[deployer]\nu1_deg = "contact"\n[contact]\nrelease_margin_s = 200.0\n')
    code = main(["design", str(path), "--json"])
    out, err = capsys.readouterr()
    assert code == 0 and f"revolution {resolved.deployer.release_revolution}" in err and "Svalbard" in err


def test_burn2_inside_puts_burn_2_in_a_contact():
    m = _mission_with(ground_station=[default_mission().ground_station[0].model_dump(), TROLL],
                      deployer={"u1_deg": "contact"}, contact={"burn2": "inside", "burn2_margin_s": 30.0})
    contacts = ground_contacts(m, 1.0)
    c, t1 = release_contact(m, contacts)
    t2 = t1 + m.aim.k * math.pi / carrier_mean_u_rate_rad_s(m)
    assert c.start_s + m.contact.release_margin_s <= t1 <= c.end_s - m.contact.release_margin_s
    assert any(d.start_s + 30.0 <= t2 <= d.end_s - 30.0 for d in contacts)
    after, _ = release_contact(m.replace(contact={"burn2": "after"}), contacts)
    assert after.start_s <= c.start_s


@pytest.mark.parametrize("changes, message", [
    ('[deployer]\nu1_deg = "contact"\n[contact]\nrelease_margin_s = 3600.0\nsearch_days = 0.5\n',
     'deployer.u1_deg = \'contact\': must be a contact of a ground station that fits within contact.search_days = '
     '0.5 d of the epoch (8 contacts, none with the release contact.release_margin_s = 3600 s after its start and '
     'before its end)'),
    ('[deployer]\nu1_deg = "soon"\n', "deployer.u1_deg = 'soon': must be in [0, 360) deg or \"contact\""),
    ('[deployer]\nu1_deg = 400.0\n', "deployer.u1_deg = 400.0: must be in [0, 360) deg or \"contact\""),
    ('ground_station = []\n[deployer]\nu1_deg = "contact"\n',
     "deployer.u1_deg = 'contact': must be used with at least one [[ground_station]] entry"),
    ('[[ground_station]]\nname = "X"\nlatitude_deg = 95.0\nlongitude_deg = 0.0\naltitude_m = 0.0\n'
     'min_elevation_deg = 5.0\n', "ground_station.0.latitude_deg = 95.0 deg: must be in [-90, 90] deg"),
    ('[[ground_station]]\nname = "X"\nlatitude_deg = 5.0\nlongitude_deg = 0.0\naltitude_m = 0.0\n',
     "missing key ground_station.0.min_elevation_deg"),
    ('[contact]\nrelease_margin_s = -1.0\n', "contact.release_margin_s = -1.0 s: must be in [0, 3600] s"),
])
def test_contact_input_errors_are_one_line(tmp_path, capsys, changes, message):
    path = write_mission(tmp_path / "m.toml", changes) if "[[" not in changes else tmp_path / "m.toml"
    if "[[" in changes:  # an array of tables: appended to the whole file
        from missionfile import full_mission_text

        path.write_text(full_mission_text(drop=("ground_station",)) + changes, encoding="utf-8")
    code = main(["design", str(path)])
    out, err = capsys.readouterr()
    assert code == 2 and out == "" and err.count("\n") == 1
    assert message in err, err


def test_the_built_in_mission_keeps_u1_88_with_its_station():
    m = default_mission()
    assert m.deployer.u1_deg == 88.0 and m.deployer.release_revolution == 0 and m.ground_station
    assert resolve_contact_release(m) == (m, ())
    assert load_mission(None) == m
    with pytest.raises(InputError, match="resolved from the ground contacts first"):
        carrier_release_time_s(m.replace(deployer={"u1_deg": "contact"}))


def test_the_optimizer_searches_u1_only_inside_the_contacts():
    from safesep.studies.design.contactwindows import contact_u1_windows
    from safesep.studies.design.optimize import optimize_design

    # recontact at 1e-3: the built-in 1e-4 needs 38 411 samples (the search's rule, studies.acceptance.chance)
    m = _mission_with(optimize={"u1_free": True, "u1_in_contacts": True, "candidates": 12}, contact={"search_days": 0.3},
                      acceptance={"recontact_max": 0.001})
    windows = contact_u1_windows(m)
    contacts = ground_contacts(m, 0.3)
    margin = m.contact.release_margin_s
    # Every arc is the mean u over release times [start + margin, end - margin] of a contact.
    for c in contacts:
        lo, hi = mean_u_deg(m, c.start_s + margin), mean_u_deg(m, c.end_s - margin)
        assert any(a <= lo + 1e-9 and hi - 1e-9 <= b for a, b in windows.arcs)
    r = optimize_design(m, samples=4000, seed=1)
    searched = [c.u1_deg for c in r.candidates]
    assert len(set(searched)) > 1 and all(any(a - 1e-9 <= u <= b + 1e-9 for a, b in windows.arcs) for u in searched)
    rel = r.to_dict()["contact_release"]
    assert rel["u1_deg"] == r.best.u1_deg and rel["station"] == "Svalbard"
    c = next(c for c in contacts if c.start == rel["contact_start"])
    assert c.start_s + margin - one_millisecond <= rel["release_s"] <= c.end_s - margin + one_millisecond
    resolved = m.replace(deployer={"u1_deg": rel["u1_deg"], "release_revolution": rel["release_revolution"]})
    assert carrier_release_time_s(resolved) == pytest.approx(rel["release_s"], abs=one_microsecond)
    from safesep.io.text.optimizetext import optimize_text

    assert f"the best u1 is released in the contact with Svalbard {rel['contact_start']}" in optimize_text(r)
    with pytest.raises(InputError, match="optimize.u1_in_contacts"):
        contact_u1_windows(m.replace(optimize={"u1_min_deg": 200.0, "u1_max_deg": 210.0}))
