"""The NRLMSIS 2.1 atmosphere (issue 26): pymsis against NRL's published reference output, the
space-weather file against pymsis' own reader, the orbit-averaged density of the linear model,
and the mission file's one-line errors."""

import argparse
from pathlib import Path

import numpy as np
import pytest

from missionfile import write_mission
from safesep.dynamics.atmosphere import (geodetic_from_gcrs, msis_density_at_gcrs, orbit_averaged_density_kg_m3,
                                         release_tai_s)
from safesep.dynamics.propagation import carrier_initial_state
from safesep.errors import InputError
from safesep.io.invocation import command_mission
from safesep.io.formats.spaceweather import space_weather_indices
from safesep.mission.files import default_mission, load_mission
from safesep.physics.atmosphere import msis_density_kg_m3

#: Rows of ``msis2.1_test_ref_dp.txt``, the reference output of the test program of NRL's NRLMSIS 2.1
#: release (04 Apr 2022; J. Emmert, D. Drob, M. Jones Jr.; inputs msis2.1_test_in.txt, legacy gtd8d
#: interface, double precision; a copy ships in pymsis' tests): iyd (yyddd), UT [s], altitude [km],
#: geodetic latitude, longitude [deg], F10.7a, F10.7 [sfu], Ap, and the total mass density rho as
#: printed [g/cm^3], four significant digits.
NRL_REFERENCE_ROWS = [
    (9051, 37540, 318.9, 28.8, 55.6, 69.7, 69.0, 5.0, 0.6509e-14),
    (81306, 49104, 322.0, -55.0, 94.3, 221.5, 225.9, 5.0, 0.3174e-13),
    (80228, 60210, 400.6, 15.2, -112.7, 180.0, 186.9, 5.0, 0.4354e-14),
    (89039, 31499, 500.0, 42.6, -71.5, 225.1, 216.4, 14.0, 0.1034e-14),
    (6257, 18301, 500.0, -47.6, 125.3, 77.6, 82.9, 4.0, 0.1879e-15),
]
#: Four printed digits: the last is at most 1e-3 of the value (rounding to it half that); pymsis
#: evaluates the model in single precision.
four_digits = 1e-3
G_CM3_TO_KG_M3 = 1e3


def _utc(iyd, sec):
    year = iyd // 1000
    year += 1900 if year > 60 else 2000
    return np.datetime64(f"{year}-01-01") + np.timedelta64(iyd % 1000 - 1, "D") + np.timedelta64(sec, "s")


@pytest.mark.parametrize("row", NRL_REFERENCE_ROWS, ids=lambda r: f"{r[2]}km")
def test_pymsis_reproduces_nrl_reference_output(row):
    iyd, sec, alt_km, lat, lon, f107a, f107, ap, rho_g_cm3 = row
    rho = msis_density_kg_m3(_utc(iyd, sec), lat, lon, alt_km * 1e3, f107, f107a, ap)
    assert rho == pytest.approx(rho_g_cm3 * G_CM3_TO_KG_M3, rel=four_digits)


def test_msis_density_broadcasts():
    rho = msis_density_kg_m3("2026-01-01T00:00:00", np.zeros((2, 1)), np.array([0.0, 90.0, 180.0]), 515e3,
                             150.0, 150.0, 4.0)
    assert rho.shape == (2, 3) and np.all(rho[0] == rho[1])
    high = msis_density_kg_m3("2026-01-01T00:00:00", 0.0, 0.0, 515e3, 250.0, 250.0, 4.0)
    assert high > rho[0, 0]  # more solar flux, denser thermosphere


def test_geodetic_of_the_pole_and_the_equator():
    one_metre = 1.0
    # the GCRS z axis is the pole of J2000; at 2026 precession has moved it about 0.14 deg
    lat, lon, alt = geodetic_from_gcrs(np.array([[0.0, 7e6], [0.0, 0.0], [7e6, 0.0]]), 8.2e8)
    assert 89.8 < lat[0] < 90.0 and abs(lat[1]) < 0.3
    b_wgs84_m = 6356752.314245  # WGS84 polar radius (NIMA TR8350.2)
    assert abs(alt[0] - (7e6 - b_wgs84_m)) < 10.0 * one_metre + 7e6 * (1 - np.cos(np.radians(90 - lat[0])))


# -- the space-weather file ---------------------------------------------------------------

PYMSIS_SW_FILE = Path(__import__("pymsis").__file__).parent / "tests" / "f107_ap_test_data.txt"


@pytest.mark.skipif(not PYMSIS_SW_FILE.is_file(), reason="pymsis' test data not installed")
@pytest.mark.parametrize("day", ["2000-01-02", "2000-03-17", "2000-07-15", "2000-11-20"])
def test_space_weather_as_pymsis_reads_it(monkeypatch, day):
    from pymsis import utils

    monkeypatch.setattr(utils, "_SPACE_WEATHER", utils._SpaceWeatherState(PYMSIS_SW_FILE))
    monkeypatch.setattr(utils, "_F107_AP_DEFAULT_FILE", PYMSIS_SW_FILE)  # never a download
    f107, f107a, ap = utils.get_f107_ap(np.datetime64(day + "T12:00"))
    assert space_weather_indices(PYMSIS_SW_FILE, day + "T12:00:00") == (f107[0], f107a[0], ap[0, 0])


SW_HEADER = ("DATE,BSRT,ND,KP1,KP2,KP3,KP4,KP5,KP6,KP7,KP8,KP_SUM,AP1,AP2,AP3,AP4,AP5,AP6,AP7,AP8,AP_AVG,CP,C9,"
             "ISN,F10.7_OBS,F10.7_ADJ,F10.7_DATA_TYPE,F10.7_OBS_CENTER81,F10.7_OBS_LAST81,F10.7_ADJ_CENTER81,"
             "F10.7_ADJ_LAST81\n")


def _sw_row(day, ap, f107, f107a):
    return f"{day},2600,1,{','.join(['10'] * 8)},80,{','.join([str(ap)] * 8)},{ap},0.3,1,60,{f107},{f107},OBS,{f107a},{f107a},{f107a},{f107a}\n"


def _nrlmsis_mission(tmp_path, drag_toml, name="m.toml"):
    return write_mission(tmp_path / name, f"[drag]\nenabled = true\n{drag_toml}", drop=("drag.density_kg_m3",))


def _load(path):
    return command_mission(argparse.Namespace(command="design", mission=str(path)))


def test_mission_with_space_weather_file(tmp_path):
    (tmp_path / "sw.csv").write_text(SW_HEADER + _sw_row("2025-12-31", 12, 180.5, 170.0)
                                     + _sw_row("2026-01-01", 7, 190.0, 171.0), encoding="utf-8")
    path = _nrlmsis_mission(tmp_path, 'model = "nrlmsis"\nspace_weather_file = "sw.csv"\n')
    mission, notes = _load(path)
    d = mission.drag
    assert (d.f107_sfu, d.f107a_sfu, d.ap) == (180.5, 171.0, 7.0)  # the previous day's F10.7, the day's mean and Ap
    assert d.density_kg_m3 == orbit_averaged_density_kg_m3(mission)
    assert "sw.csv" in notes[0] and "averaged over one revolution" in notes[1]


@pytest.mark.parametrize("rows, message", [
    ([("2026-01-01", 7, 190.0, 171.0)], "must be a file with rows for 2025-12-31 (F10.7 of the previous day) and 2026-01-01 "
     "(the mission epoch's day); the file covers 2026-01-01 to 2026-01-01"),
    ([("2025-12-31", 7, 190.0, 171.0), ("2026-01-01", -1, 190.0, 171.0)], "must be a file giving AP_AVG on 2026-01-01 (it reads '-1')"),
    ([("2025-12-31", 7, "", 171.0), ("2026-01-01", 7, 190.0, 171.0)], "must be a file giving F10.7_OBS on 2025-12-31 (it reads '')"),
])
def test_bad_space_weather_file_one_line(tmp_path, rows, message):
    (tmp_path / "sw.csv").write_text(SW_HEADER + "".join(_sw_row(*r) for r in rows), encoding="utf-8")
    path = _nrlmsis_mission(tmp_path, 'model = "nrlmsis"\nspace_weather_file = "sw.csv"\n')
    with pytest.raises(InputError) as exc:
        _load(path)
    assert str(exc.value) == f"drag.space_weather_file = '{tmp_path / 'sw.csv'}': {message}"


def test_space_weather_file_missing_or_not_csv(tmp_path):
    path = _nrlmsis_mission(tmp_path, 'model = "nrlmsis"\nspace_weather_file = "none.csv"\n')
    with pytest.raises(InputError, match=r"none.csv: no such space weather file$"):
        _load(path)
    (tmp_path / "x.csv").write_text("a,b\n1,2\n", encoding="utf-8")
    path = _nrlmsis_mission(tmp_path, 'model = "nrlmsis"\nspace_weather_file = "x.csv"\n')
    with pytest.raises(InputError, match=r"x.csv': must be a CelesTrak space-weather CSV file .*\(missing DATE, "):
        _load(path)


# -- the mission file -----------------------------------------------------------------------

@pytest.mark.parametrize("drag_toml, message", [
    ('model = "nrlmsis"\nf107_sfu = 150.0\nap = 4.0\n',
     "drag.f107a_sfu is missing: drag.model = 'nrlmsis' needs f107_sfu, f107a_sfu and ap, or a space_weather_file "
     "(f107a_sfu in sfu)"),
    ('model = "nrlmsis"\nf107_sfu = 150.0\nf107a_sfu = 150.0\nap = 4.0\ndensity_kg_m3 = 1e-12\n',
     "[drag] density_kg_m3 = 1e-12 kg/m^3: must be left out with [drag] model = 'nrlmsis' (the density is computed "
     "by NRLMSIS 2.1, averaged over the carrier's orbit)"),
    ('model = "nrlmsis"\nspace_weather_file = "sw.csv"\nap = 4.0\n',
     "[drag] ap = 4.0: must be left out with [drag] space_weather_file (the file's values at the epoch are used)"),
    ('density_kg_m3 = 1e-12\nf107_sfu = 150.0\n',
     "[drag] f107_sfu = 150.0: must be left out with [drag] model = 'constant' (only 'nrlmsis' uses it)"),
])
def test_mission_file_one_line_errors(tmp_path, drag_toml, message):
    from safesep.mission.schema import MissionError

    path = _nrlmsis_mission(tmp_path, drag_toml)
    with pytest.raises(MissionError) as exc:
        load_mission(path)
    assert str(exc.value) == f"{path}: {message}"


@pytest.mark.parametrize("drag, message", [
    ({"model": "nrlmsis", "f107_sfu": 20.0}, "mission: drag.f107_sfu = 20.0 sfu: must be in [50, 400] sfu"),
    ({"model": "nrlmsis", "ap": 500.0}, "mission: drag.ap = 500.0: must be in [0, 400]"),
    ({"space_weather_file": "sw.csv"}, "mission: drag.space_weather_file = 'sw.csv': must be left out with drag.model = "
     "'constant' (only 'nrlmsis' reads space weather)"),
])
def test_schema_bounds(drag, message):
    from safesep.mission.schema import MissionError

    with pytest.raises(MissionError) as exc:
        default_mission().replace(drag=drag)
    assert str(exc.value) == message


# -- the orbit average --------------------------------------------------------------------

@pytest.fixture(scope="module")
def msis_mission():
    return default_mission().replace(drag={"model": "nrlmsis", "f107_sfu": 150.0, "f107a_sfu": 150.0, "ap": 4.0})


def test_orbit_average_converges_and_brackets(msis_mission):
    rho = orbit_averaged_density_kg_m3(msis_mission)
    fine = orbit_averaged_density_kg_m3(msis_mission, samples=2880)
    assert rho == pytest.approx(fine, rel=1e-6)  # periodic trapezoid rule: 360 samples are plenty
    # the release point's density, from the state every nonlinear run starts from, is inside the orbit's range
    r0, _ = carrier_initial_state(msis_mission)
    at_release = float(msis_density_at_gcrs(r0, release_tai_s(msis_mission), 150.0, 150.0, 4.0))
    assert 0.3 * rho < at_release < 3.0 * rho
    # solar maximum: denser; the indices default to the mission's
    assert orbit_averaged_density_kg_m3(msis_mission, f107_sfu=250.0, f107a_sfu=250.0) > 2.0 * rho
    assert orbit_averaged_density_kg_m3(msis_mission, 150.0, 150.0, 4.0) == rho


def test_command_mission_resolves_once_and_constant_is_unchanged(tmp_path):
    path = _nrlmsis_mission(tmp_path, 'model = "nrlmsis"\nf107_sfu = 70.0\nf107a_sfu = 72.0\nap = 3.0\n')
    mission, notes = _load(path)
    assert mission.drag.density_kg_m3 == orbit_averaged_density_kg_m3(mission)
    assert notes == (f"[drag] density_kg_m3 = {mission.drag.density_kg_m3:.6g} kg/m^3: NRLMSIS 2.1 averaged over "
                     "one revolution of the carrier from the release (F10.7 = 70 sfu, F10.7a = 72 sfu, Ap = 3)",)
    assert 1e-14 < mission.drag.density_kg_m3 < 1e-12  # solar minimum at 515 km
    plain, plain_notes = command_mission(argparse.Namespace(command="design", mission=None))
    assert plain.drag.density_kg_m3 == 1e-12 and plain_notes == ()


def test_campaign_takes_the_orbit_average(tmp_path):
    """A campaign file is read by its own loader: it resolves the NRLMSIS density as command_mission does."""
    from safesep.campaign.plan import load_campaign

    path = _nrlmsis_mission(tmp_path, 'model = "nrlmsis"\nf107_sfu = 150.0\nf107a_sfu = 150.0\nap = 4.0\n')
    campaign = load_campaign(path)
    assert campaign.mission.drag.density_kg_m3 == orbit_averaged_density_kg_m3(campaign.mission) != 1e-12
