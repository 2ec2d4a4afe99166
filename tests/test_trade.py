"""Trade studies (issue 14): grid of mission fields, feasibility and the binding constraint."""

import json
import math

import pytest

from safesep.cli import main
from safesep.constants import DEG_RAD
from safesep.errors import InputError
from safesep.mission.files import default_mission
from safesep.studies.design.trade import TRADE_FIELDS, parse_vary, run_trade

from missionfile import write_mission

#: The built-in mission with recontact judged at 1e-3: its 1e-4 needs 38 411 samples at least (the
#: search's rule, safesep.studies.acceptance.chance), these trades run 4000.
RECONTACT_1E3 = "[acceptance]\nrecontact_max = 0.001\n"


def test_unknown_field_lists_those_that_can_vary(capsys):
    assert main(["trade", "--vary", "aim.ade_m=500:600:3"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("safesep: error: --vary = 'aim.ade_m=500:600:3': must be FIELD=START:STOP:COUNT")
    for f in ("deployer.dv_m_s", "deployer.error_fraction", "constraints.camera_half_fov_r_deg", "carrier.altitude_m"):
        assert f in err and f in TRADE_FIELDS


def test_grid_value_outside_the_schema_names_the_field():
    with pytest.raises(InputError, match="deployer.error_fraction"):
        run_trade(None, "deployer.error_fraction=0.5:1.5:3", samples=500, candidates=10)


def test_deployer_dv_trade_becomes_infeasible_by_eq_11_against_the_camera(capsys, tmp_path):
    """a de_min = 4 e~/n (Eq. 11) grows with dv: above dv = tan(6.8 deg) 5 km n / 0.4 the
    camera limit (Eq. 12) is below it; the trade names Table 2 (a de) there."""
    n = 1.103173e-3  # SPEC
    dv_limit = math.tan(6.8 * DEG_RAD) * 5000.0 * n / (4 * 0.1)
    assert 1.6 < dv_limit < 1.7
    write_mission(tmp_path / "m.toml", RECONTACT_1E3)
    code = main(["trade", str(tmp_path / "m.toml"), "--vary", "deployer.dv_m_s=1.41:2.0:2", "--samples", "4000",
                 "--candidates", "10", "--json"])
    assert code == 0
    d = json.loads(capsys.readouterr().out)
    ok, bad = d["points"]
    assert ok["feasible"] and ok["values"] == {"deployer.dv_m_s": 1.41} and "best" in ok
    assert not bad["feasible"] and bad["binding"] == ["Table 2 (a de)"]


def test_two_fields_give_the_product_grid():
    t = run_trade(default_mission().replace(acceptance={"recontact_max": 0.001}),
                  ["deployer.dv_m_s=1.2:1.41:2", "constraints.camera_half_fov_r_deg=6.8:7.5:2"],
                  samples=4000, candidates=10)  # 3838 at least: the 0.1 % chance constraints
    assert len(t.points) == 4 and t.fields == ["deployer.dv_m_s", "constraints.camera_half_fov_r_deg"]
    assert all(p["feasible"] for p in t.points)


def test_parse_vary_grid():
    assert parse_vary("carrier.altitude_m=500000:600000:3") == ("carrier.altitude_m", [500000.0, 550000.0, 600000.0])


def test_figure_option_writes_a_png_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "trade.png"
    args = ["trade", "--vary", "deployer.dv_m_s=1.41:2.0:2", "--samples", "500", "--candidates", "10",
            "--figure", str(out)]
    assert main(args) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()
    assert main(args) == 2
    assert "--figure" in capsys.readouterr().err
