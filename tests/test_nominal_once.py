"""The nominal trajectory's events computed once per design and setting (issue 31: ``safesep design``
asked for them three times): the design's checks, its camera explanation and the report share them,
and any change of what they depend on computes them again."""

import dataclasses

import numpy as np
import pytest

from safesep.mission import camera as cam_mod
from safesep.mission.advice import camera_explanation
from safesep.mission.camera import camera_of, camera_view, nominal_events
from safesep.mission.design import design_separation
from safesep.mission.files import default_mission


@pytest.fixture
def counted(monkeypatch):
    """The number of times the events are computed (not taken from the memo)."""
    calls = []
    real = cam_mod._events

    def counting(*args):
        calls.append(args[2])
        return real(*args)

    monkeypatch.setattr(cam_mod, "_events", counting)
    return calls


def test_the_camera_explanation_reuses_the_designs_events(counted):
    m = default_mission()
    d = design_separation(m)  # its checks compute the events at the mission's p
    assert len(counted) == 1
    e = camera_explanation(d, m)
    assert len(counted) == 1  # the other admissible k takes camera_view, not the whole events
    assert e["range_max_m"] == nominal_events(d, m, m.montecarlo.p_m_s)["range_max_m"]


def test_the_memo_gives_the_numbers_of_a_fresh_computation(counted):
    m = default_mission()
    d = design_separation(m)
    p = m.montecarlo.p_m_s
    kept = nominal_events(d, m, p)
    fresh = cam_mod._events(d, m, p, camera_of(m), True)
    assert kept.keys() == fresh.keys()
    assert all(np.array_equal(kept[k], fresh[k], equal_nan=True) for k in kept)
    kept["d3_min_m"] = -1.0  # a caller's change of its copy does not reach the memo
    assert nominal_events(d, m, p)["d3_min_m"] == fresh["d3_min_m"]


@pytest.mark.parametrize("change", [
    lambda m: (m.replace(camera={"detection_range_m": 20000.0}), 0.055),
    lambda m: (m.replace(drag={"enabled": False}), 0.055),
    lambda m: (m.replace(montecarlo={"e24_hours": 12.0}), 0.055),
    lambda m: (m, 0.06),
])
def test_whatever_the_events_depend_on_computes_them_again(counted, change):
    m = default_mission()
    d = design_separation(m)
    other, p = change(m)
    before = len(counted)
    got = nominal_events(d, other, p)
    assert len(counted) == before + 1
    fresh = cam_mod._events(d, other, p, camera_of(other), True)
    assert got.keys() == fresh.keys() and all(np.array_equal(got[k], fresh[k], equal_nan=True) for k in got)


def test_a_copy_of_the_design_starts_without_the_memo(counted):
    m = default_mission()
    d = design_separation(m)
    k = next(k for k in d.k_admissible if k != d.k)
    dk = dataclasses.replace(d, k=k, u2_rad=d.u1_rad + k * np.pi)
    before = len(counted)
    nominal_events(dk, m, m.montecarlo.p_m_s)
    assert len(counted) == before + 1
    assert dk == dataclasses.replace(dk)  # the memo is no field: equality, dict and copies do not see it
    assert "_nominal_events_memo" not in d.to_dict()


def test_camera_view_is_the_events_own_numbers():
    m = default_mission()
    d = design_separation(m)
    p = np.array([0.03, 0.055, 0.08])
    full, view = nominal_events(d, m, p), camera_view(d, m, p)
    assert set(view) == {"cam_out_frac", "first_out_s", "range_max_m", "range_max_t_s"}
    assert all(np.array_equal(view[k], full[k], equal_nan=True) for k in view)


def test_a_charts_designs_together_give_each_designs_own_bits_and_fill_its_memo(counted):
    """nominal_events_of (the design chart's 576 designs at one k and p): the trajectories of
    designs that share n, u1, u2 and drag in one NominalPath, every field of every design the same
    bits as the design alone; a design at another k computed in its own group; afterwards each
    design's nominal_events comes from its memo (no computation)."""
    m = default_mission()
    designs = [design_separation(m.replace(aim={"ade_m": a, "adi_m": i}), checks=False)
               for a in np.linspace(520.0, 590.0, 6) for i in np.linspace(300.0, 420.0, 5)]
    other_k = next(k for k in designs[0].k_admissible if k != designs[0].k)
    designs.append(design_separation(m.replace(aim={"k": other_k}), checks=False))
    assert len({d.u2_rad for d in designs}) == 2
    alone = [cam_mod._events(d, m, 0.06, camera_of(m), True) for d in designs]
    counted.clear()
    together = cam_mod.nominal_events_of(designs, m, 0.06)
    assert counted == []  # none computed alone
    for a, b in zip(alone, together):
        assert a.keys() == b.keys()
        for k in a:
            assert a[k] == b[k] or (np.isnan(a[k]) and np.isnan(b[k])), k
    assert [nominal_events(d, m, 0.06) for d in designs] == together and counted == []
