"""What to change when a design check fails: one sentence naming the mission fields and the
values that would make the check pass.

>>> from safesep.mission.files import default_mission
>>> m = default_mission().replace(deployed={"area_m2": 0.002})
>>> print(check_advice("safety 3", m))  # doctest: +NORMALIZE_WHITESPACE
differential drag must widen the gap: with the released satellite leading, the released
satellite's ballistic coefficient B = c_D A/m must exceed the carrier's, but it is 0.0046 m²/kg
against the carrier's 0.00789 m²/kg: raise [deployed] area_m2 above 0.00343 m² or lower
[deployed] mass_kg below 0.583 kg (or lower the carrier's B, or change [constraints] configuration)
"""

from __future__ import annotations

from ..physics.drag import ballistic_drag_coefficient

__all__ = ["check_advice", "camera_explanation"]


def _safety3(mission):
    c, d = mission.carrier, mission.deployed
    b_c = ballistic_drag_coefficient(c.drag_coefficient, c.area_m2, c.mass_kg)
    b_d = ballistic_drag_coefficient(d.drag_coefficient, d.area_m2, d.mass_kg)
    leading = mission.constraints.configuration == "leading"
    # Leading: dB = B_deployed - B_carrier > 0 widens the gap; following: the carrier's B must be the larger.
    small, big, name, section = (d, c, "the released satellite", "deployed") if leading else \
        (c, d, "the carrier", "carrier")
    b_small, b_big = (b_d, b_c) if leading else (b_c, b_d)
    other = "carrier's" if leading else "released satellite's"
    area_m2 = b_big * small.mass_kg / small.drag_coefficient
    mass_kg = small.drag_coefficient * small.area_m2 / b_big
    where = "leading" if leading else "following"
    return (f"differential drag must widen the gap: with the released satellite {where}, {name}'s ballistic "
            f"coefficient B = c_D A/m must exceed the {other}, but it is {b_small:.3g} m²/kg against the {other} "
            f"{b_big:.3g} m²/kg: raise [{section}] area_m2 above {area_m2:.3g} m² or lower [{section}] mass_kg "
            f"below {mass_kg:.3g} kg (or lower the {other.split(chr(39))[0]}'s B, or change [constraints] "
            f"configuration)")


_ADVICE = {"safety 3": _safety3}


def check_advice(identifier, mission):
    """What to change for the failing check ``identifier`` (one sentence), or None where no
    advice is written for it."""
    fn = _ADVICE.get(identifier)
    return None if fn is None else fn(mission)


def _along_track_parts(design, mission, p_m_s, t_after_s):
    """The mean along-track separation aδλ [m] at burn 2 and ``t_after_s`` [s] after it, and the
    along-track oscillation's amplitude 2aδe [m], of the nominal trajectory (Eq. 2 with the
    nominal drag)."""
    import numpy as np

    from ..physics.drag import drag_roe_m
    from ..physics.roe import propagate_keplerian
    from .camera import nominal_path

    path = nominal_path(design, mission, p_m_s)
    x2 = path.x2[:, 0]
    u = path.u2_rad + path.n_rad_s * float(t_after_s)
    later = propagate_keplerian(x2, path.u2_rad, u)[1] + float(drag_roe_m(path.c_m, u, path.u2_rad)[1])
    return float(x2[1]), float(later), 2.0 * float(np.hypot(x2[2], x2[3]))


def camera_explanation(design, mission, p_m_s=None, events=None) -> dict:
    """Why the nominal trajectory (:func:`safesep.mission.camera.nominal_events`) is in or out
    of the camera's view over the camera window, in one sentence (``text``), and what design
    change would keep it in view (``advice``: each admissible k that would, the detection range
    or the window that would; None when it is in view), with the numbers behind them.

    >>> from safesep.mission.files import default_mission
    >>> from safesep.mission.design import design_separation
    >>> m = default_mission()
    >>> e = camera_explanation(design_separation(m), m)
    >>> e["in_view"], e["cause"], [k["k"] for k in e["k_in_view"]]
    (False, 'range', [1])
    """
    import dataclasses
    import math

    from .camera import camera_of, camera_view, nominal_events

    p = float(mission.montecarlo.p_m_s if p_m_s is None else p_m_s)
    cam = camera_of(mission)
    ev = nominal_events(design, mission, p, cam) if events is None else events
    w0, w1 = cam.window_s
    fov_out, rng_out = ev["cam_fov_out_frac"] > 0.0, ev["cam_range_out_frac"] > 0.0
    out = {"in_view": not (fov_out or rng_out), "cause": "range" if rng_out and not fov_out else
           "field of view" if fov_out and not rng_out else "range and field of view" if fov_out else None,
           "window_s": [w0, w1], "range_m": cam.range_m, "first_out_s": ev["first_out_s"],
           "out_fraction": ev["cam_out_frac"], "range_max_m": ev["range_max_m"], "range_max_t_s": ev["range_max_t_s"],
           "fov_r_max_deg": ev["fov_r_max_deg"], "fov_n_max_deg": ev["fov_n_max_deg"], "k_in_view": [], "advice": None}
    adl2, adl_t, two_ade = _along_track_parts(design, mission, p, ev["range_max_t_s"])
    out.update(adlambda_e2_m=adl2, adlambda_at_max_m=adl_t, two_ade_m=two_ade)
    window = f"the window ({w0:g}–{w1:g} s after burn 2)"
    if out["in_view"]:
        out["text"] = (f"The nominal trajectory stays in the camera's view over the camera window ({w0:g}–{w1:g} s after "
                       f"burn 2): its largest distance, "
                       f"{ev['range_max_m']:.0f} m, is within the {cam.range_m:g} m range, and its largest angles "
                       f"from the boresight ({ev['fov_r_max_deg']:.2f}° in R, {ev['fov_n_max_deg']:.2f}° in N) within "
                       f"the half fields of view; a sample out of view leaves it by its own dispersion.")
        return out
    first = ev["first_out_s"]
    parts = []
    if rng_out:
        drift = adl_t - adl2
        parts.append(f"beyond the {cam.range_m:g} m range from {first:.0f} s after burn 2, for "
                     f"{100 * ev['cam_range_out_frac']:.0f} % of {window}: its mean along-track separation, "
                     f"aδλ = {adl2:.0f} m at burn 2{f' and {drift:+.0f} m of drift' if abs(drift) >= 0.5 else ''}, "
                     f"plus the along-track oscillation 2aδe = {two_ade:.0f} m reach {ev['range_max_m']:.0f} m "
                     f"(Table 1's visibility 1 checks aδλ_F = {abs(design.adlambda_f_m[design.k]):.0f} m alone)")
    if fov_out:
        parts.append(f"outside the field of view from {first:.0f} s after burn 2: up to {ev['fov_r_max_deg']:.2f}° in R "
                     f"and {ev['fov_n_max_deg']:.2f}° in N from the boresight, against half fields of view of "
                     f"{mission.constraints.camera_half_fov_r_deg:g}° and {mission.constraints.camera_half_fov_n_deg:g}°")
    out["text"] = "The nominal trajectory itself is " + "; and ".join(parts) + "."
    # What would bring it in: another admissible k (Eq. 15), a longer range, a shorter window.
    for k in design.k_admissible:  # the same impulses, burn 2 at u1 + k pi (Eqs. 10, 14-15): no new design
        if k == design.k:
            continue
        dk = dataclasses.replace(design, k=k, u2_rad=design.u1_rad + k * math.pi)
        ek = camera_view(dk, mission, p, cam)
        if ek["cam_out_frac"] == 0.0:
            out["k_in_view"].append({"k": k, "adlambda_f_m": abs(dk.adlambda_f_m[k]), "range_max_m": ek["range_max_m"]})
    ways = [f"k = {k['k']} (aδλ_F = {k['adlambda_f_m']:.0f} m, at most {k['range_max_m']:.0f} m away)"
            for k in out["k_in_view"]]
    if rng_out and not fov_out:
        ways.append(f"a range of at least {math.ceil(ev['range_max_m']):.0f} m")
    if first > w0:
        ways.append(f"a window ending by {first:.0f} s")
    out["advice"] = ("In view with " + ", ".join(ways[:-1]) + (" or " if len(ways) > 1 else "") + ways[-1]
                     + "; safesep optimize searches for such a design.")
    return out
