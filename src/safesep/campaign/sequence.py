"""A release sequence for N = 100+ satellites (issue 34): ejection times, directions and spring
speeds within what the dispensers offer (``[[campaign.dispenser]]``: each satellite's range of
speeds; ``[campaign]``: the stage's pointing cone about ``axis_rtn`` and the spacing limits), such
that every pair meets the campaign's limits on the nominal release, with a margin against the
dispersions; beside it the naive sequence (every satellite along the axis at one speed: all
with the same drift).

The construction is the ordered drift of :mod:`safesep.campaign.design`, made a ladder at the
sigma level of the separation (:mod:`safesep.campaign.ladder`). A satellite's along-track drift is
set by the along-track part x of its ejection (a da = 2 dv_T / n, Eq. 3; drift 3 x per second,
Eq. 2); two satellites on the same side never pass each other when the earlier one drifts faster,
so the top rungs are released first (as SpaceX's Rideshare Payload User's Guide asks of multiple
deployments: "the fastest deployment is first"), the sides the cone allows (ahead, behind) each a
ladder from the stage outward whose neighbours are k standard deviations of their separation at the
identification time beyond separability_m (:mod:`safesep.campaign.separation`: both satellites'
speed and pointing errors and their B), k the largest the dispensers allow; the required k is
``[campaign] design_max_probability``'s (:func:`safesep.campaign.separation.required_level`), and a
design below it is reported infeasible with its pairs and why (:class:`SequenceDesign`'s
``feasibility``). Each satellite flies the slowest spring its dispenser allows for its x with a
cross-track part of :data:`CROSS_TRACK_FACTOR` (1 + margin) min_distance_m n (:func:`e_i_speeds`:
no radial part, its e and i vectors relative to the stage parallel, Eq. 3 of T and N parts at one u)
whose sign is its side's (dv_N / dv_T > 0 for all: the relative e/i vectors of every pair near
parallel, those of two sides too), and x at least the floor that keeps its return to the stage's
plane half a revolution later (1 + margin) min_distance_m away and its relative e vector to the
stage min_distance_m at the required level (:func:`rn_floor`; the R-N distance of parallel e/i
vectors, :mod:`safesep.campaign.rnseparation`); a direction outside the cone loses its cross-track
part until inside. The
releases come one by one: each at the shortest gap (:func:`gaps`, within the spacing limits) at
which it stays (1 + margin) min_distance_m from every satellite already out on the nominal release
and with its along-track ejection error at plus and minus :data:`ROBUST_SIGMA` pair standard
deviations (:func:`safesep.campaign.nominal.sat_pair_rows`), with its side's cross-track sign unless
only the other keeps the margin; the ladder is built on guessed release times, then
again on those found (:data:`LADDER_PASSES`). The margin is searched from :data:`MARGINS`' largest
down to the first sequence whose every pair meets the limits on the nominal release
(:func:`safesep.campaign.nominal.violating_pairs`).

>>> from safesep.campaign.plan import campaign_from_dict
>>> sats = [{"name": f"S{k}", "direction_rtn": [0, -1, 0], "release_time_s": 60.0 * k} for k in range(6)]
>>> c = campaign_from_dict({"deployed": sats, "campaign": {"max_off_axis_deg": 180.0, "window_h": 12.0}})
>>> d = design_sequence(c)
>>> d.designed["violating_pairs"], d.naive["violating_pairs"] > 0
(0, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..constants import ARCSEC_RAD
from ..mission.campaignfile import dispenser_of
from ..physics.impulses import impulse_roe_change
from .ladder import best_level, fitting_count, ladder_of, largest_error, side_assignment, speed_of, x_min_of
from .judgement import judge
from .nominal import sat_pair_rows
from .pairs import body_events, nominal_inputs, pair_list, roe_at
from .separation import pair_separation, required_level

__all__ = ["speed_ranges", "rn_floor", "ladder_schedule", "naive_schedule", "SequenceDesign", "design_sequence", "MARGINS",
           "ROBUST_SIGMA", "gaps", "judge", "ladder_at", "feasibility_advice"]

#: Standard deviations of a pair's along-track ejection error under which each release keeps its
#: margin (its own error, times sqrt(2) for the two of the pair, both ways).
ROBUST_SIGMA = 2.0
#: The margins over min_distance_m a release keeps from those already out, tried largest first.
MARGINS = (2.0, 1.0, 0.5, 0.25, 0.0)
DESIGN_MARGIN = MARGINS[0]
#: The cross-track part of every ejection, in units of (1 + margin) min_distance_m n (:func:`e_i_speeds`).
CROSS_TRACK_FACTOR = 2.0
#: Passes of ladder and releases: the first ladder on guessed release times, the second on the
#: first pass's (the level is judged on the last pass's times, :func:`judge`).
LADDER_PASSES = 2


def speed_ranges(campaign):
    """Per satellite the (slowest, fastest) spring speed [m/s] it may fly: its dispenser's range,
    else its own speed (``dv_m_s`` or ``[deployer] dv_m_s``) only."""
    out = []
    for s, dv in zip(campaign.sats, campaign.plan.dv_rtn_m_s):
        d = dispenser_of(s, campaign.settings)
        v = float(np.linalg.norm(dv))
        out.append((v, v) if d is None else (d.dv_min_m_s, d.dv_max_m_s))
    return np.array(out).reshape(-1, 2)


def _sides(settings):
    """The signs of dv_T the cone allows (-1: ejected against the flight direction, drifts ahead)."""
    axis = np.asarray(settings.axis_rtn, dtype=float) / np.linalg.norm(settings.axis_rtn)
    ok = [sg for sg in (-1.0, 1.0) if math.degrees(math.acos(np.clip(sg * axis[1], -1, 1))) <= settings.max_off_axis_deg]
    return ok or [-1.0 if axis[1] <= 0.0 else 1.0]


def _direction(sign, x, s, north, settings):
    """Unit direction (3,) and speed [m/s] of an ejection with along-track part sign x and the
    rest of speed s cross-track (``north`` +1 or -1); inside the cone, losing its cross-track part
    if need be (an along-track direction outside the cone: the axis)."""
    axis = np.asarray(settings.axis_rtn, dtype=float) / np.linalg.norm(settings.axis_rtn)
    limit = math.radians(settings.max_off_axis_deg)
    for shrink in np.linspace(1.0, 0.0, 21):
        r = shrink * math.sqrt(max(s * s - x * x, 0.0))
        v = np.array([0.0, sign * x, north * r])
        if np.linalg.norm(v) > 0.0 and math.acos(np.clip(v @ axis / np.linalg.norm(v), -1, 1)) <= limit + 1e-12:
            return v / np.linalg.norm(v), float(np.linalg.norm(v))
    return axis, s


def _release(campaign, x, speeds, signs, order, margin, prefer):
    """Release times [s] (N,), unit directions (N, 3), speeds [m/s] (N,) and cross-track signs (N,)
    of satellites with along-track parts ``x`` and ``speeds`` on sides ``signs``, released in
    ``order``: each at the shortest gap (:func:`gaps`) that keeps it (1 + ``margin``) min_distance_m
    from every satellite already out, nominally and with its along-track ejection error at
    +/- :data:`ROBUST_SIGMA` pair standard deviations, the cross-track sign ``prefer`` (N,) unless
    only the other keeps the margin (where none does: the gap and sign that keep it farthest)."""
    settings = campaign.settings
    n_sat = len(order)
    sat_sig, _ = campaign.sigmas()
    sig_t = np.array([math.hypot(sf * xj, sa * math.sqrt(max(v * v - xj * xj, 0.0)))
                      for (sf, sa), xj, v in zip(sat_sig, x, speeds)])  # the along-track error, 1 sigma
    # the longest sequence's window (every gap the longest): the pairs' windows end no earlier than the design's
    timed = campaign.with_schedule(np.arange(n_sat) * settings.spacing_max_s, np.tile(settings.axis_rtn, (n_sat, 1)))
    plan = timed.plan
    inputs = nominal_inputs(timed)
    hist = body_events(plan, inputs)
    target = (1.0 + margin) * campaign.min_distance_m()
    dirs, out_v, times, norths = np.empty((n_sat, 3)), np.empty(n_sat), np.empty(n_sat), np.empty(n_sat)
    x_sat, u_sat = np.zeros((6, n_sat)), np.zeros(n_sat)
    t = 0.0
    c_sat = nominal_inputs(timed).drag_scale_m[:, 0]
    for rank, j in enumerate(order):
        best = None
        for gap in (gaps(settings) if rank else (0.0,)):
            u_j = float(plan.u_of_t(t + gap))
            carrier = roe_at(hist, inputs, 0, u_j)[:, 0]
            cands = []  # (north, corner): nominal, and the pair's along-track error at ROBUST_SIGMA
            for north in (prefer[j], -prefer[j]):
                d, v = _direction(signs[j], x[j], speeds[j], north, settings)
                for corner in (0.0, 1.0, -1.0):
                    dv = d * v + np.array([0.0, corner * ROBUST_SIGMA * math.sqrt(2.0) * sig_t[j], 0.0])
                    cands.append((north, d, v, carrier + impulse_roe_change(dv, u_j, plan.n_rad_s)))
            scores = _closest_many(timed, x_sat, u_sat, c_sat, order[:rank], j, u_j, [c[3] for c in cands])
            for k in (0, 3):  # the north sign: the smallest of its three corners
                north, d, v, roe = cands[k]
                score = float(np.min(scores[k:k + 3]))
                if best is None or (score >= target) > (best[0] >= target) or (
                        (score >= target) == (best[0] >= target) and score > best[0] and best[0] < target):
                    best = (score, t + gap, u_j, d, v, roe, north)  # the first that keeps the margin
            if best[0] >= target:  # the shortest gap that keeps the margin
                break
        _, times[j], u_sat[j], dirs[j], out_v[j], x_sat[:, j], norths[j] = best
        t = times[j]
    return times, dirs, out_v, norths


def e_i_speeds(campaign, margin):
    """(smallest along-track part, cross-track part) [m/s] of every ejection at ``margin``: a
    satellite ejected with along-track part x and cross-track r comes back to the stage's orbital
    plane half a revolution later at the distance x sqrt(16 + 9 pi^2) / n (4 x / n radially, 3 pi x / n
    along track; Eq. 3 and the Clohessy-Wiltshire motion), kept at (1 + margin) min_distance_m; and
    r / n, its relative inclination vector (Eq. 3), is (1 + margin) min_distance_m: two neighbours
    of opposite cross-track signs are twice that apart in N when they pass along track."""
    d = (1.0 + margin) * campaign.min_distance_m() * campaign.plan.n_rad_s
    return d / math.sqrt(16.0 + 9.0 * math.pi ** 2), CROSS_TRACK_FACTOR * d


def _sat_sigmas(campaign):
    """Per satellite its ejection's speed and attitude 1-sigma errors: (sigma_f (N,), sigma_att [rad] (N,))."""
    return np.array(campaign.sigmas()[0]).reshape(-1, 2).T


def rn_floor(campaign, cross_m_s, level, sigmas=None):
    """Per satellite the smallest along-track part x [m/s] (N,) whose relative e vector to the
    stage, 2 x / n (Eq. 3), keeps min_distance_m at ``level`` standard deviations of its error along
    itself, 2 sqrt(sigma_f^2 x^2 + sigma_att^2 cross^2) / n (:mod:`safesep.campaign.rnseparation`;
    bounded by the sum of the two terms): x (1 - k sigma_f) = n min_distance_m / 2 + k sigma_att cross.
    ``sigmas``: (sigma_f (N,), sigma_att [rad] (N,)), default the campaign's."""
    sf, sa = (_sat_sigmas(campaign) if sigmas is None else
              (np.asarray(sigmas[0], dtype=float), np.asarray(sigmas[1], dtype=float)))
    k = float(level)
    base = 0.5 * campaign.plan.n_rad_s * campaign.min_distance_m()
    return (base + k * sa * cross_m_s) / np.maximum(1.0 - k * sf, 0.1)


def _floor(campaign, margin, sigmas=None):
    """The ladder's along-track floor [m/s] (N,) and cross-track part [m/s] at ``margin``: the
    return half a revolution later (:func:`e_i_speeds`) and :func:`rn_floor` at the required level."""
    x_floor, cross = e_i_speeds(campaign, margin)
    k_req = required_level(campaign.settings.design_max_probability)
    return np.maximum(x_floor, rn_floor(campaign, cross, k_req, sigmas)), cross


def _ladder_x(campaign, times, ranges, sides, margin):
    """The ladder (:mod:`safesep.campaign.ladder`) on release times ``times`` [s]: its level, x
    [m/s] (N,), fit (N,) bool, spring speeds [m/s] (N,) and the Ladder."""
    n = len(campaign.sats)
    signs = _side_signs(sides, n)
    trial = campaign.with_schedule(times, np.array([[0.0, sg, 0.0] for sg in signs]), ranges[:, 0])
    lad = ladder_of(trial, ranges, sides, campaign.settings.max_off_axis_deg, *_floor(campaign, margin))
    k, x, ok = best_level(lad)
    return k, x, ok, np.array([speed_of(lad, j, x[j]) for j in range(n)]), lad


def _side_signs(sides, n):
    signs = np.empty(n)
    for sg, sats in sides:
        signs[list(sats)] = sg
    return signs


def ladder_schedule(campaign, margin=DESIGN_MARGIN):
    """The sigma-ladder sequence (module text) at ``margin`` over min_distance_m: release times [s]
    (N,), unit directions (N, 3), speeds [m/s] (N,) in the campaign's satellite order, and the
    ladder's numbers (``level``, ``fits``: per satellite whether its rung fits, ``ladder``, ``times``:
    the release times [s] it was built on, ``margin``)."""
    settings = campaign.settings
    ranges = speed_ranges(campaign)
    n = len(campaign.sats)
    sides = side_assignment(ranges, _sides(settings))
    signs = _side_signs(sides, n)
    # the cross-track sign with the side (dv_N / dv_T > 0 for every satellite): each satellite's e and i
    # vectors relative to the stage parallel, so those of every pair near parallel (opposite sides too)
    prefer = signs.copy()
    guess = np.arange(n) * float(np.median(gaps(settings)))  # release times for the first ladder
    times = guess[np.argsort(np.argsort(-ranges[:, 1], kind="stable"))]
    for _ in range(LADDER_PASSES):  # the ladder on the last pass's release times, then the releases again
        lad_times = times
        k, x, ok, speeds, lad = _ladder_x(campaign, times, ranges, sides, margin)
        order = np.argsort(-x, kind="stable")  # the top rungs first: no later satellite catches an earlier one
        times, dirs, out_v, norths = _release(campaign, x, speeds, signs, order, margin, prefer)
    # the ladder once more on the release times found (the releases kept): taken if no worse nominally
    k2, x2, ok2, speeds2, lad2 = _ladder_x(campaign, times, ranges, sides, margin)
    again = [_direction(signs[j], x2[j], speeds2[j], norths[j], settings) for j in range(n)]
    dirs2, v2 = np.array([a[0] for a in again]), np.array([a[1] for a in again])
    before, after = (judge(campaign.with_schedule(times, dd, vv)) for dd, vv in ((dirs, out_v), (dirs2, v2)))
    if after["violating_pairs"] <= before["violating_pairs"] and (
            after["separation"]["smallest_level"] > before["separation"]["smallest_level"]):
        return times, dirs2, v2, {"level": k2, "fits": ok2, "ladder": lad2, "times": times, "margin": margin}
    return times, dirs, out_v, {"level": k, "fits": ok, "ladder": lad, "times": lad_times, "margin": margin}


def ladder_at(campaign, times, margin):
    """The :class:`safesep.campaign.ladder.Ladder` of ``campaign`` on release times ``times`` [s] at
    ``margin`` (as :func:`ladder_schedule` builds it) and its level [-]."""
    ranges = speed_ranges(campaign)
    k, _, _, _, lad = _ladder_x(campaign, np.asarray(times, dtype=float), ranges,
                                side_assignment(ranges, _sides(campaign.settings)), margin)
    return lad, k


def feasibility_advice(campaign, ladder):
    """What would make the ladder of :func:`ladder_schedule` (``ladder``) hold all N satellites at
    the required level: the largest spring-speed 1-sigma error [-] and, apart, the largest attitude
    1-sigma error [arcsec] of every ejection (the other as now; the ladder on the same release times
    with its variances and floors of that error, :func:`safesep.campaign.ladder.largest_error`; None
    if not even an exact one does), and how many satellites fit as now."""
    lad = ladder["ladder"]
    k_req = required_level(campaign.settings.design_max_probability)
    sf_now, sa_now = _sat_sigmas(campaign)
    ranges = np.stack([lad.lo_m_s, lad.hi_m_s], axis=1)

    def trial(sf, sa):
        floor, _ = _floor(campaign, ladder["margin"], (sf, sa))
        return replace(lad, sigma_f=sf, sigma_att_rad=sa,
                       x_min_m_s=x_min_of(ranges, campaign.settings.max_off_axis_deg, floor))

    speed = largest_error(lambda e: trial(np.full_like(sf_now, e), sa_now), float(np.max(sf_now)), k_req)
    att = largest_error(lambda e: trial(sf_now, np.full_like(sa_now, e * ARCSEC_RAD)),
                        float(np.max(sa_now)) / ARCSEC_RAD, k_req)
    return {"satellites": len(campaign.sats), "satellites_fitting_now": fitting_count(lad, k_req), "required_level": k_req,
            "speed_sigma_now": float(np.max(sf_now)), "largest_speed_sigma_all_fit": speed,
            "attitude_sigma_arcsec_now": float(np.max(sa_now)) / ARCSEC_RAD, "largest_attitude_sigma_arcsec_all_fit": att}


def gaps(settings):
    """The release gaps [s] tried, shortest first: spacing_min_s times 1.25^k up to spacing_max_s."""
    lo, hi = settings.spacing_min_s, settings.spacing_max_s
    k = np.arange(0, 200)
    g = np.unique(np.clip(max(lo, 1.0) * 1.25 ** k, lo, hi))
    return g[g <= hi]


def _closest_many(timed, x_sat, u_sat, c_sat, earlier, j, u_j, roes):
    """Per candidate ROE [m] (6,) of satellite j released at ``u_j`` [rad] (``roes``), its smallest
    nominal 3-D distance [m] to the ``earlier`` satellites (inf if none), from their ROE after
    release ``x_sat`` (6, N) at their release u ``u_sat`` (N,); drag scales ``c_sat`` (N + 1,) [m]."""
    earlier = np.asarray(earlier, dtype=int)
    if earlier.size == 0:
        return np.full(len(roes), np.inf)
    n = x_sat.shape[1]
    m = len(roes)
    x = np.concatenate([x_sat, np.stack(roes, axis=1)], axis=1)  # the candidates as satellites n..n+m-1
    u = np.concatenate([u_sat, np.full(m, u_j)])
    c = np.concatenate([c_sat, np.full(m, c_sat[j + 1])])
    first = np.tile(earlier, m)
    later = np.repeat(n + np.arange(m), earlier.size)
    rows = sat_pair_rows(timed, first, later, timed.resolve_distance_m(), x, u, c)
    return np.min(rows["d3_min_m"].reshape(m, earlier.size), axis=1)


def naive_schedule(campaign, duration_s=None):
    """The naive sequence: every satellite along the axis at one speed (the median of the fastest
    speeds, within each satellite's range), at equal gaps over ``duration_s`` (default: the
    campaign's own first-to-last release time, else one minute a gap): all with the same drift."""
    ranges = speed_ranges(campaign)
    v = np.clip(np.median(ranges[:, 1]), ranges[:, 0], ranges[:, 1])
    n = len(campaign.sats)
    own = max(campaign.plan.release_t_s) - min(campaign.plan.release_t_s)
    span = (own if own > 0.0 else 60.0 * (n - 1)) if duration_s is None else duration_s
    axis = np.asarray(campaign.settings.axis_rtn, dtype=float) / np.linalg.norm(campaign.settings.axis_rtn)
    return np.linspace(0.0, span, n), np.tile(axis, (n, 1)), v


@dataclass
class SequenceDesign:
    """The designed sequence (per satellite, in the campaign's order: release time [s], unit
    direction (3,), spring speed [m/s]) and the naive one beside it, each judged on the nominal
    release of every pair and on its separation under the dispersions (:func:`judge`); ``feasibility``
    whether the design meets the limits at the required level, and if not which pairs fail and why."""

    release_t_s: list
    directions_rtn: list
    dv_m_s: list
    margin: float
    naive: dict
    designed: dict
    candidates: list
    feasibility: dict

    def to_dict(self):
        return {"method": "sigma ladder of ordered drift (safesep.campaign.sequence, safesep.campaign.ladder): "
                          "neighbours k standard deviations of their separation at the identification time beyond "
                          "separability_m (k the largest that fits the dispensers), slow springs near the stage, the "
                          "top rungs released first, alternating sides; each release at the shortest gap that keeps "
                          "(1 + margin) min_distance_m from those out, nominally and at +/- 2 sigma of the pair's "
                          "along-track error",
                "release_t_s": self.release_t_s, "directions_rtn": self.directions_rtn, "dv_m_s": self.dv_m_s,
                "margin": self.margin, "naive": self.naive, "designed": self.designed, "candidates": self.candidates,
                "feasibility": self.feasibility}


def _feasibility(campaign, t, d, v, ladder, judged):
    """Whether the designed sequence meets the limits at the required level; if not, the pairs below
    it (body, body, level, probability of losing separability, mean and sigma [m]), why, and where the
    ladder does not hold them all, what would (:func:`feasibility_advice`)."""
    sep_j = judged["separation"]
    k_req = sep_j["required_level"]
    rn_j = judged["rn_separation"]
    ok = judged["violating_pairs"] == 0 and sep_j["pairs_below_level"] == 0 and rn_j["pairs_below_level"] == 0
    out = {"status": "feasible" if ok else "infeasible", "required_level": k_req,
           "max_probability_per_pair": sep_j["max_probability_per_pair"], "ladder_level": ladder["level"],
           "satellites": len(campaign.sats)}
    if ok:
        return {**out, "why": f"every pair separable at {k_req:.2f} sigma or more, every pair that comes within "
                              f"{rn_j['near_m']:g} m apart in R-N at {k_req:.2f} sigma or more; no pair violates a "
                              "constraint on the nominal release", "advice": None, "pairs_below": []}
    fit = fitting_count(ladder["ladder"], k_req)
    sep = pair_separation(campaign.with_schedule(t, d, v))
    names, pairs = campaign.body_names, pair_list(len(campaign.sats) + 1)
    below = np.nonzero(sep["level"] < k_req)[0]
    below = below[np.argsort(sep["level"][below], kind="stable")]
    why = []
    if sep_j["pairs_below_level"]:
        why.append(f"the dispensers' along-track speeds hold {fit} of the {len(campaign.sats)} satellites on ladders "
                   f"{k_req:.2f} sigma apart (the stage's {len(ladder['ladder'].sides)} side(s), each satellite within "
                   f"its dispenser's speeds); all of them fit at {ladder['level']:.2f} sigma: "
                   f"{sep_j['pairs_below_level']} pairs below {k_req:.2f} sigma, the worst "
                   f"{' - '.join(sep_j['largest_p_lost_pair'])} losing separability with probability "
                   f"{sep_j['largest_p_lost']:.3g}")
    if rn_j["pairs_below_level"]:
        why.append(f"{rn_j['pairs_below_level']} of the {rn_j['pairs_near']} pairs that come within "
                   f"{rn_j['near_m']:g} m have relative e/i vectors whose R-N distance is below {k_req:.2f} sigma "
                   f"(the worst {' - '.join(rn_j['smallest_level_pair'])} at {rn_j['smallest_level']:.2f} sigma)")
    if judged["violating_pairs"]:
        why.append(f"{judged['violating_pairs']} pairs violate a constraint on the nominal release")
    advice = feasibility_advice(campaign, ladder) if sep_j["pairs_below_level"] else None
    return {**out, "satellites_fitting_at_required_level": fit, "why": "; ".join(why), "advice": advice,
            "pairs_below_columns": ["body", "body", "level", "p_lost", "mean_separation_m", "sigma_m"],
            "pairs_below": [[names[pairs[q][0]], names[pairs[q][1]], round(float(sep["level"][q]), 3),
                             float(sep["p_lost"][q]), round(float(sep["mu_m"][q]), 1),
                             round(float(sep["sigma_m"][q]), 1)] for q in below]}


def design_sequence(campaign, margins=MARGINS) -> SequenceDesign:
    """The sigma-ladder sequence of ``campaign`` for the first of ``margins`` (largest first) whose
    sequence has no violating pair on the nominal release (else the one with the fewest), judged
    under the dispersions, its feasibility, and the naive sequence of the same release span beside it."""
    best, cands = None, []
    for margin in margins:
        t, d, v, ladder = ladder_schedule(campaign, margin)
        j = judge(campaign.with_schedule(t, d, v))
        cands.append({"margin": margin, **j})
        if best is None or j["violating_pairs"] < best[5]["violating_pairs"]:
            best = (ladder, margin, t, d, v, j)
        if j["violating_pairs"] == 0:
            break
    ladder, margin, t, d, v, j = best
    tn, dn, vn = naive_schedule(campaign, float(t.max() - t.min()))
    naive = judge(campaign.with_schedule(tn, dn, vn))
    return SequenceDesign([float(x) for x in t], [[float(y) for y in x] for x in d], [float(x) for x in v], margin,
                          {"schedule": f"every satellite along the axis at {float(np.median(vn)):.2f} m/s, equal gaps",
                           **naive}, j, cands, _feasibility(campaign, t, d, v, ladder, j))
