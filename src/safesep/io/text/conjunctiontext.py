"""The text and JSON of ``safesep conjunction`` (issue 32): one CDM's conjunction assessed
(:func:`safesep.conjunction.assess.assess_conjunction`), as a table of the methods and the
recommendation against NASA CARA's 1e-4 threshold.

>>> d = {"cdm": {"file": "x.cdm", "message_id": "M", "tca_utc": "2000-01-01T00:00:00.000000",
...              "objects": ["A", "B"], "hbr_source": "option --hbr-m"},
...      "hbr_m": 1.0, "window_s": [-10.0, 10.0], "dynamics": "two-body", "miss_distance_m": 100.0,
...      "relative_speed_m_s": 7500.0, "mahalanobis_distance": 3.0,
...      "conjunction_duration_s": {"tau0": -0.1, "tau1": 0.1, "validity_half_width": 0.2},
...      "pc_2d": 1e-6, "pc_2d_valid": True, "pc_2d_invalid_because": [], "pc_mc": None, "pc_3d": None,
...      "max_pc_over_covariance_scale": {"pc": 2e-5, "scale": 2.1}, "recommended_method": "2d",
...      "recommendation": "below"}
>>> print(conjunction_text(d).splitlines()[0])
conjunction M (x.cdm): A and B, TCA 2000-01-01T00:00:00.000000 UTC
"""

from __future__ import annotations

__all__ = ["conjunction_text", "cdm_summary"]

_NAMES = {"2d": "2-D (Foster)", "mc": "Monte Carlo", "3d": "3-D Nc (Hall)"}


def cdm_summary(cdm, source, hbr_source):
    """The ``cdm`` part of the JSON: the file, message, TCA (UTC) and object names."""
    from ...physics.timescales import tai_s_to_iso

    return {"file": str(source), "message_id": cdm.message_id, "originator": cdm.originator,
            "tca_utc": tai_s_to_iso(cdm.tca_tai_s, "UTC", 6), "objects": [o.object_name for o in cdm.objects],
            "hbr_source": hbr_source}


def _g(x, digits=4):
    return "-" if x is None else f"{x:.{digits}g}"


def conjunction_text(d) -> str:
    """The table of a conjunction's assessment dict (:meth:`Assessment.to_dict` plus ``cdm``)."""
    c = d["cdm"]
    dur = d["conjunction_duration_s"]
    t0, t1 = d["window_s"]
    lines = [f"conjunction {c['message_id']} ({c['file']}): {c['objects'][0]} and {c['objects'][1]}, "
             f"TCA {c['tca_utc']} UTC",
             f"  hard-body radius       {d['hbr_m']:g} m ({c['hbr_source']})",
             f"  window                 TCA {t0:+.6g} s to TCA {t1:+.6g} s, {d['dynamics']}",
             f"  miss distance          {_g(d['miss_distance_m'], 6)} m",
             f"  relative speed         {_g(d['relative_speed_m_s'], 6)} m/s",
             f"  Mahalanobis distance   {_g(d['mahalanobis_distance'])} (encounter plane)",
             f"  conjunction duration   TCA {dur['tau0']:+.4g} s to TCA {dur['tau1']:+.4g} s (Coppola), "
             f"validity half-width {dur['validity_half_width']:.4g} s",
             "",
             f"  {'method':<16}{'Pc':<13}{'95 % interval':<26}valid"]
    why = "; ".join(d["pc_2d_invalid_because"])
    lines.append(f"  {_NAMES['2d']:<16}{_g(d['pc_2d'], 5):<13}{'-':<26}" + ("yes" if d["pc_2d_valid"] else f"no: {why}"))
    mc = d.get("pc_mc")
    if mc is not None:
        ci = f"[{mc['ci95'][0]:.4g}, {mc['ci95'][1]:.4g}]"
        how = "importance sampling" if mc["importance_sampling"] else "plain sampling"
        lines.append(f"  {_NAMES['mc']:<16}{_g(mc['estimate'], 5):<13}{ci:<26}yes ({mc['samples']} samples, {how}, "
                     f"seed {mc['seed']}, {mc['hits']} hits)")
    if d.get("pc_3d") is not None:
        lines.append(f"  {_NAMES['3d']:<16}{_g(d['pc_3d'], 5):<13}{'-':<26}yes (Nc = {d['nc_3d']:.5g})")
    mx = d["max_pc_over_covariance_scale"]
    scale = ("as the covariance shrinks to nothing: the miss is inside the hard-body radius" if mx["scale"] == 0.0
             else f"with the covariance's sigmas times {mx['scale']:.3g}")
    lines += ["", f"  maximum Pc over covariance scale (Alfano): {_g(mx['pc'])}, {scale}",
              f"  recommended: {_NAMES.get(d['recommended_method'], d['recommended_method'])}: {d['recommendation']}"]
    return "\n".join(lines)
