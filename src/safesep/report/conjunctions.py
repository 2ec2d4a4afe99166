"""The report's section on the collision probability of the nominal plan's close approaches
(issue 32): each approach's Pc, its method and NASA CARA's 1e-4 threshold
(:func:`safesep.studies.risk.conjunctions.conjunction_study`), one CCSDS CDM per approach in the
report folder's ``cdm/`` (:mod:`safesep.io.formats.cdmwrite`), and the figure a CARA analyst draws: the
Pc of the closest approach against a common scale of both covariances (Alfano 2005).

The section's data is ``summary["sections"]["conjunctions"]``; its CDM texts travel under
``_cdm_texts`` until :func:`write_cdms` writes them and leaves their names in ``cdm_files``.
"""

from __future__ import annotations

import datetime as _dt

import numpy as np

from ..constants import CARA_PC_THRESHOLD
from ..conjunction.nc3d import nc3d
from ..conjunction.pc2d import pc_against_scale
from ..io.formats.cdm import Cdm, CdmObject
from ..io.formats.cdmwrite import cdm_text
from ..physics.timescales import utc_iso_to_tai_s
from ..studies.risk.conjunctions import ConjunctionStudy, conjunction_study
from .figurestyle import FIG_WIDTH_IN, LIMIT

__all__ = ["conjunction_section", "approach_cdms", "write_cdms", "figure_pc_against_scale", "SCALES", "NC_SCALES"]

#: Covariance scales of the figure's 2-D curve and of its 3-D Nc points [-].
SCALES = np.geomspace(0.1, 10.0, 81)
NC_SCALES = (0.25, 0.5, 1.0, 2.0, 4.0)


def _now_tai_s():
    return utc_iso_to_tai_s(_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%f"))


def approach_cdms(study: ConjunctionStudy, creation_tai_s=None):
    """``{file name: CDM text}``: one KVN CDM per close approach, the carrier as object 1."""
    m = study.mission
    c = m.conjunction
    created = _now_tai_s() if creation_tai_s is None else float(creation_tai_s)
    out = {}
    for ap, a in zip(study.approaches, study.assessments):
        method = {"2d": "FOSTER-1992"}.get(a.recommended_method)
        how = {"2d": "the 2-D Pc (Foster's integral)", "mc": "safesep's Monte Carlo at TCA (CARA SDMC style)",
               "3d": "the 3-D Nc (Coppola's rate, Hall 2021)"}[a.recommended_method]
        carrier = CdmObject(m.carrier.name, m.carrier.object_id, ap.r_carrier_m, ap.v_carrier_m_s,
                            c.covariance_rtn("carrier"), m.carrier.object_id, covariance_method="DEFAULT",
                            maneuverable="YES", object_type="PAYLOAD", comments=(f"covariance: {c.carrier_source}",))
        dep = CdmObject(m.deployed.name, m.deployed.object_id, ap.r_deployed_m, ap.v_deployed_m_s,
                        c.covariance_rtn("deployed"), m.deployed.object_id, covariance_method="DEFAULT",
                        maneuverable="NO", object_type="PAYLOAD", comments=(f"covariance: {c.deployed_source}",))
        cdm = Cdm(study.release_tai_s + ap.t_s, (carrier, dep), a.hbr_m, created, m.ccsds.originator,
                  f"SAFESEP-CA{ap.index:02d}", collision_probability=a.recommended_pc, collision_probability_method=method,
                  comments=(f"safesep: close approach {ap.index} of the nominal plan, {ap.t_s:.1f} s after the release, "
                            f"on the truth model ({a.dynamics})", f"Pc by {how}; NASA CARA's maneuver threshold 1e-4"))
        out[f"approach_{ap.index:02d}.cdm"] = cdm_text(cdm)
    return out


def write_cdms(out_dir, section):
    """Write the section's CDMs (``_cdm_texts``) into ``out_dir/cdm/`` and list them in ``cdm_files``."""
    if section is None:
        return []
    texts = section.pop("_cdm_texts", {})
    section["cdm_files"] = []
    if not texts:
        return []
    folder = out_dir / "cdm"
    folder.mkdir(exist_ok=True)
    for name, text in texts.items():
        (folder / name).write_text(text, encoding="utf-8")
    section["cdm_files"] = [f"cdm/{name}" for name in texts]
    return section["cdm_files"]


def _curve(study: ConjunctionStudy, k):
    """The figure's data for approach index ``k``: the 2-D Pc over :data:`SCALES`, the 3-D Nc over
    :data:`NC_SCALES` (where the 2-D method is not valid), the Monte Carlo point."""
    from ..conjunction.encounter import encounter

    ap, a = study.approaches[k], study.assessments[k]
    cc, cd = study.covariances[k]
    enc = encounter(ap.r_carrier_m, ap.v_carrier_m_s, cc, ap.r_deployed_m, ap.v_deployed_m_s, cd, a.hbr_m)
    pc2 = pc_against_scale(enc.miss_plane_m, enc.cov_plane_m2, a.hbr_m, SCALES)
    nc = []
    if not a.validity.valid:
        forces = study.forces                     # the truth model's, as for the approaches
        for s in NC_SCALES:
            n = nc3d(ap.r_carrier_m, ap.v_carrier_m_s, cc * s * s, ap.r_deployed_m, ap.v_deployed_m_s, cd * s * s,
                     a.hbr_m, ap.window_s, forces)
            nc.append(n.pc)
    return {"index": ap.index, "scales": SCALES.tolist(), "pc_2d": np.asarray(pc2).tolist(),
            "nc_scales": list(NC_SCALES) if nc else [], "pc_3d": nc, "max_pc": a.max_pc, "max_pc_scale": a.max_pc_scale,
            "mc": None if a.pc_mc is None else {"estimate": a.pc_mc.estimate, "ci95": list(a.pc_mc.ci95)},
            "valid_2d": a.validity.valid}


def figure_pc_against_scale(curve):
    """Pc of one approach against the scale k of both covariances' sigmas: the 2-D Pc, the 3-D
    Nc, the Monte Carlo at k = 1, Alfano's maximum, CARA's 1e-4."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(FIG_WIDTH_IN, 4.6), layout="constrained")
    ax = fig.add_subplot()
    k = np.asarray(curve["scales"])
    p2 = np.asarray(curve["pc_2d"], dtype=float)
    style = "-" if curve["valid_2d"] else ":"
    ax.plot(k, np.where(p2 > 0, p2, np.nan), style, color="tab:blue",
            label="2-D Pc (Foster)" + ("" if curve["valid_2d"] else ", not valid for this encounter"))
    if curve["pc_3d"]:
        y = np.asarray(curve["pc_3d"], dtype=float)
        ax.plot(curve["nc_scales"], np.where(y > 0, y, np.nan), "s-", color="tab:green", ms=5, label="3-D Nc (Hall)")
    if curve["mc"] is not None and curve["mc"]["estimate"] > 0:
        e, (lo, hi) = curve["mc"]["estimate"], curve["mc"]["ci95"]
        ax.errorbar([1.0], [e], yerr=[[e - lo], [hi - e]], fmt="o", color="tab:purple", ms=5,
                    label="Monte Carlo at TCA, 95 % interval")
    if curve["max_pc_scale"] > 0:
        ax.plot([curve["max_pc_scale"]], [curve["max_pc"]], "v", color="tab:blue", ms=7,
                label=f"maximum 2-D Pc over the scale (Alfano) {curve['max_pc']:.2g}")
    ax.axhline(CARA_PC_THRESHOLD, color=LIMIT, ls="--", label="NASA CARA maneuver threshold 1e-4")
    at_one = [v for v in (np.interp(0.0, np.log(k), p2), curve["mc"]["estimate"] if curve["mc"] else 0.0,
                          curve["pc_3d"][curve["nc_scales"].index(1.0)] if curve["pc_3d"] else 0.0) if v > 0.0]
    low = min(at_one + [CARA_PC_THRESHOLD])
    ax.set_ylim(max(10.0 ** (np.floor(np.log10(low)) - 4.0), 1e-30), 2.0)   # decades around k = 1, not underflow
    ax.axvline(1.0, color="0.6", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("scale of both covariances' standard deviations, k")
    ax.set_ylabel("probability of collision")
    ax.set_title(f"Close approach {curve['index']}: Pc against covariance scale")
    ax.legend(loc="lower right", fontsize=8)
    return fig


def conjunction_section(study, n, nm=None):
    """(data, {stem: (Figure, caption)}) of the section for the report's study (its mission,
    design and seed; ``n`` the Monte Carlo samples per approach)."""
    cs = conjunction_study(study.mission, design=study.design, nm=nm, seed=study.seed, samples=n)
    d = cs.to_dict()
    d["title"] = "Collision probability of the close approaches (conjunction grade)"
    d["_cdm_texts"] = approach_cdms(cs)
    d["scale_curve"] = None
    figs = {}
    worst = cs.worst()
    if worst is not None:
        curve = _curve(cs, worst)
        d["scale_curve"] = curve
        cap = (f"Pc of close approach {curve['index']} (the largest Pc of the plan) against a common scale k of both "
               "bodies' orbit-determination sigmas (k = 1: the mission's). The dashed line is NASA CARA's 1e-4 maneuver "
               "threshold; the triangle, the largest 2-D Pc any scale gives (Alfano 2005).")
        figs["conjunction_pc_scale"] = (figure_pc_against_scale(curve), cap)
    return d, figs
