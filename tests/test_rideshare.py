"""Rideshare-scale campaigns (issue 34): the screening before the Monte Carlo (its result equals
the unscreened one pair for pair, every cleared pair carries its proof and the proof holds on
every sample of the envelope), the designed sequence against the naive one on the 120-satellite
example, the one-line errors of the dispensers and the screening's settings, the keys of
``safesep campaign --json`` the README documents, and the separability at its sigma level (the
closed form against the Monte Carlo's draws, a designed sequence that meets it, the old ladder's
spacing that does not, an infeasible design reported with its pairs). Small inputs: a 20-satellite subset of
``examples/campaigns/rideshare_120.toml`` (written in a temporary folder) and a few hundred
samples; the 120-satellite run at 100 samples."""

import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

from safesep.campaign.montecarlo import draw_inputs, pair_rows, run_campaign_mc
from safesep.campaign.plan import load_campaign
from safesep.campaign.screening import SLACK_M, screen_pairs
from safesep.campaign.sequence import design_sequence, judge
from safesep.cli import main

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGNS = ROOT / "examples" / "campaigns"
RIDESHARE = CAMPAIGNS / "rideshare_120.toml"
NAIVE = CAMPAIGNS / "rideshare_120_naive.toml"

#: The 20-satellite subset of issue 34's "What must be shown" and the samples of its runs.
SUBSET_SATS = 20
SAMPLES = 300
SEED = 5

#: A sample of the dispersions the proofs must hold on; the screening at one standard deviation
#: leaves a third of the samples' inputs outside its envelope: the screened run computes those in full.
TIGHT_SIGMA = 1.0
#: Rounding of the example's release times in the file (one decimal) [s] and of its spring speeds
#: and unit directions (4 and 6 decimals): the design it holds, as written by rideshare_120.py.
file_rounding_s = 0.05
file_rounding_m_s = 1e-4


def subset_file(src: Path, count: int, dst: Path) -> Path:
    """``src`` with its first ``count`` [[deployed]] entries only (its header, dispensers and
    settings unchanged)."""
    head, *entries = src.read_text(encoding="utf-8").split("\n[[deployed]]\n")
    assert len(entries) > count
    dst.write_text(head + "".join("\n[[deployed]]\n" + e for e in entries[:count]), encoding="utf-8")
    return dst


def run_cli(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def subset_path(tmp_path_factory):
    return subset_file(RIDESHARE, SUBSET_SATS, tmp_path_factory.mktemp("rideshare") / "rideshare_20.toml")


@pytest.fixture(scope="module")
def subset(subset_path):
    return load_campaign(subset_path)


@pytest.fixture(scope="module")
def unscreened(subset):
    return run_campaign_mc(subset, samples=SAMPLES, seed=SEED, screening=False)


@pytest.fixture(scope="module")
def cli_120_design():
    """``safesep campaign rideshare_120.toml --samples 100 --design --json``: the 120-satellite
    example, 7 260 pairs, screened, with the designed and naive sequences."""
    code, out, err = run_cli("campaign", RIDESHARE, "--samples", 100, "--design", "--json")
    assert code == 0, err
    return json.loads(out)


def pair_numbers(result):
    """Per pair: every event's count and the minimum-distance statistics."""
    return [({k: v.count for k, v in p["probabilities"].items()}, p["min_distance_3d_m"]) for p in result.pairs]


# --- (a) the screened Monte Carlo is the unscreened one, pair for pair --------------------------


@pytest.mark.parametrize("sigma", [None, TIGHT_SIGMA], ids=["campaign_sigma", "one_sigma"])
def test_screened_monte_carlo_equals_unscreened_pair_for_pair(subset, unscreened, sigma):
    screening = screen_pairs(subset, sigma=sigma)
    assert 0 < np.count_nonzero(screening.cleared) < len(screening.pairs)  # the screening has work to skip
    screened = run_campaign_mc(subset, samples=SAMPLES, seed=SEED, screening=screening)
    assert screened.screening is screening and unscreened.screening is None
    assert pair_numbers(screened) == pair_numbers(unscreened)
    assert {k: v.count for k, v in screened.campaign.items()} == {k: v.count for k, v in unscreened.campaign.items()}
    if sigma == TIGHT_SIGMA:  # this envelope leaves samples of cleared pairs outside: they were computed in full
        outside = screening.envelope.outside(subset, draw_inputs(subset, SEED, 0, SAMPLES))
        out = [np.count_nonzero(screening.pair_outside(q, outside)) for q in np.nonzero(screening.cleared)[0]]
        assert min(out) > 0


def test_screened_equals_unscreened_where_only_the_separation_is_computed(subset_path, tmp_path):
    """With separability_m at 100 km, pairs whose distance and passes are cleared but not their
    separation (reason 4) get their separation only, and in full on their samples outside the
    one-sigma envelope: the same numbers, pair for pair."""
    text = subset_path.read_text(encoding="utf-8")
    wide = tmp_path / "wide.toml"
    wide.write_text(text.replace("separability_m = 2000.0", "separability_m = 100000.0", 1), encoding="utf-8")
    c = load_campaign(wide)
    screening = screen_pairs(c, sigma=TIGHT_SIGMA)
    assert np.count_nonzero(screening.reason == 4) > 0 and screening.separability_m == 100000.0
    screened = run_campaign_mc(c, samples=SAMPLES, seed=SEED, screening=screening)
    assert pair_numbers(screened) == pair_numbers(run_campaign_mc(c, samples=SAMPLES, seed=SEED, screening=False))
    assert any(p["probabilities"]["separability_lost"].count for p, r in zip(screened.pairs, screening.reason) if r == 4)


def test_screening_does_not_change_with_the_chunking(subset, monkeypatch):
    """Three chunks on two workers (the smallest chunk is 1024 samples), every 22nd sample's
    minimum distance kept for the percentiles (the subsample of runs above 20 000 samples, made
    small here): a cleared pair's samples outside the envelope are merged at their place, as the
    unscreened run's."""
    from safesep.campaign import montecarlo

    monkeypatch.setattr(montecarlo, "MAX_SUBSAMPLE", 100)
    samples = 2 * 1024 + 100
    one = run_campaign_mc(subset, samples=samples, seed=SEED, screening=False)
    screened = run_campaign_mc(subset, samples=samples, seed=SEED, chunk_size=1024, workers=2,
                               screening=screen_pairs(subset, sigma=TIGHT_SIGMA))
    assert pair_numbers(screened) == pair_numbers(one)
    assert {p["min_distance_3d_m"]["subsample"] for p in screened.pairs} == {-(-samples // 22)}


# --- (b) every cleared pair carries its proof, and the proof holds -----------------------------


def test_every_cleared_pair_carries_its_proof(subset):
    s = screen_pairs(subset)
    d = s.to_dict(subset.body_names)
    assert d["pairs"] == len(s.pairs) == 210 and d["cleared_count"] == np.count_nonzero(s.cleared) == len(d["cleared"])
    assert d["cleared_count"] + d["open_count"] == d["pairs"]
    assert d["cleared_columns"] == ["body", "body", "distance_bound_m", "along_track_bound_m", "separation_bound_m"]
    for a, b, d3, along, sep in d["cleared"]:
        assert a != subset.body_names[0]  # a carrier pair is never cleared (both start at the carrier)
        assert d3 >= d["distance_m"] and along > 0.0 and sep >= d["separability_m"], (a, b, d3, along, sep)
    assert d["distance_m"] == subset.resolve_distance_m() >= subset.min_distance_m()
    reasons = {r for _, _, r, _ in d["open"]}
    assert "carrier pair: both start at the carrier" in reasons


def test_no_sample_of_a_cleared_pair_violates_its_proof(subset, unscreened):
    """On every sample inside the envelope, each cleared pair's exact minimum 3-D distance (no
    resolution cap), its separation at the identification time and its passes are within the
    proof's bounds; and in the unscreened run no cleared pair has any event at all."""
    s = screen_pairs(subset)
    cleared = np.nonzero(s.cleared)[0]
    inputs = draw_inputs(subset, SEED, 0, SAMPLES)
    outside = s.envelope.outside(subset, inputs)
    rows = pair_rows(subset, inputs, [s.pairs[q] for q in cleared], cap_m=np.inf)
    checked = 0
    for q, r in zip(cleared, rows):
        inside = ~s.pair_outside(q, outside)
        checked += np.count_nonzero(inside)
        assert np.all(r["d3_min_m"][inside] >= s.distance_bound_m[q]), s.pairs[q]
        assert np.all(r["d3_min_m"][inside] >= s.distance_m), s.pairs[q]
        assert np.all(r["sep_identification_m"][inside] >= s.separation_bound_m[q]), s.pairs[q]
        assert np.all(r["along_track_passes"][inside] == 0), s.pairs[q]
        counts = {k: v.count for k, v in unscreened.pairs[q]["probabilities"].items()}
        assert not any(counts.values()), (s.pairs[q], counts)
    assert checked == cleared.size * SAMPLES  # at 5 sigma no sample of 300 leaves the envelope


#: Round-off of a mean along-track separation of ~1000 km summed from ROE [m]; the screening
#: clears with SLACK_M (1 mm) beyond each limit, far above it.
round_off_m = 1e-6


@pytest.mark.parametrize("sigma", [None, TIGHT_SIGMA], ids=["campaign_sigma", "one_sigma"])
def test_the_proof_holds_at_the_corners_of_the_envelope(subset, sigma):
    """The worst inputs the proof covers, not typical samples: every executed impulse and drag
    scale on the envelope's faces (80 %) or inside it, each component's sign at random. The
    separation is linear in the inputs, so its bound is reached at a corner (to round-off)."""
    check_proof_at_corners(subset, screen_pairs(subset, sigma=sigma))


def check_proof_at_corners(subset, s, count=400):
    """Every cleared pair of screening ``s`` within its bounds on ``count`` inputs at the envelope's faces."""
    from safesep.campaign.pairs import Inputs, nominal_inputs

    env, nom, rng = s.envelope, nominal_inputs(subset), np.random.default_rng(34)

    def corner(shape):
        return rng.choice([-1.0, 1.0], size=shape) * np.where(rng.random(shape) < 0.8, 1.0, rng.random(shape))

    inputs = Inputs(nom.dv_sats_m_s + env.dv_box_m_s[:, :, None] * corner((len(subset.sats), 3, count)),
                    nom.dv_burns_m_s + env.burn_box_m_s[:, :, None] * corner((env.burn_box_m_s.shape[0], 3, count)),
                    nom.drag_scale_m + env.drag_halfwidth_m[:, None] * corner((len(subset.sats) + 1, count)))
    cleared = np.nonzero(s.cleared)[0]
    closest_sep = np.inf
    for q, r in zip(cleared, pair_rows(subset, inputs, [s.pairs[q] for q in cleared], cap_m=np.inf)):
        assert np.all(r["d3_min_m"] >= s.distance_bound_m[q]) and np.all(r["d3_min_m"] > s.distance_m), s.pairs[q]
        assert np.all(r["sep_identification_m"] >= s.separation_bound_m[q] - round_off_m), s.pairs[q]
        assert np.all(r["sep_identification_m"] > s.separability_m) and not r["along_track_passes"].any(), s.pairs[q]
        closest_sep = min(closest_sep, float(np.min(r["sep_identification_m"] - s.separation_bound_m[q])))
    assert closest_sep < 1.0  # the corners reach the separation bound: it is tight, not loose


#: Two carrier burns between the releases (the stage's own manoeuvres, at a third and two thirds
#: of the releases): they enter the ROE of every pair released on either side of them, and the
#: screening's envelope.
BURNS = "\n[[carrier_burn]]\ntime_s = {:.1f}\ndv_rtn_m_s = [0.0, 0.3, 0.05]\n" \
        "\n[[carrier_burn]]\ntime_s = {:.1f}\ndv_rtn_m_s = [0.02, -0.2, 0.0]\n"


def test_screening_with_carrier_burns_between_the_releases(subset, subset_path, tmp_path):
    head, rest = subset_path.read_text(encoding="utf-8").split("\n[[deployed]]\n", 1)
    path = tmp_path / "burns.toml"
    t = np.sort(subset.plan.release_t_s)
    third = len(t) // 3
    burns = BURNS.format(0.5 * (t[third - 1] + t[third]), 0.5 * (t[2 * third - 1] + t[2 * third]))
    path.write_text(head + burns + "\n[[deployed]]\n" + rest, encoding="utf-8")
    c = load_campaign(path)
    unscreened = run_campaign_mc(c, samples=SAMPLES, seed=SEED, screening=False)
    for sigma in (None, TIGHT_SIGMA):
        s = screen_pairs(c, sigma=sigma)
        assert np.count_nonzero(s.cleared & s.burns_between.any(axis=1)) > 0  # cleared across a burn
        assert pair_numbers(run_campaign_mc(c, samples=SAMPLES, seed=SEED, screening=s)) == pair_numbers(unscreened)
        check_proof_at_corners(c, s, count=200)


def test_the_proof_is_a_bound_not_a_sample(subset):
    """The bounds are below the nominal release's own numbers (the nominal is inside the
    envelope) and widen with the envelope: a looser envelope clears no pair a tighter one keeps open."""
    from safesep.campaign.nominal import nominal_pair_rows

    rows = nominal_pair_rows(subset)
    tight, loose = screen_pairs(subset, sigma=TIGHT_SIGMA), screen_pairs(subset, sigma=8.0)
    for s in (tight, loose):
        q = np.nonzero(s.cleared)[0]
        assert np.all(s.distance_bound_m[q] <= rows["d3_min_m"][q] + SLACK_M)
        assert np.all(s.separation_bound_m[q] <= rows["sep_identification_m"][q] + SLACK_M)
    assert not np.any(loose.cleared & ~tight.cleared)
    assert np.count_nonzero(loose.cleared) < np.count_nonzero(tight.cleared)


# --- (c) the designed sequence against the naive one on the 120-satellite example ---------------


def test_designed_sequence_has_no_violating_pair_and_the_naive_ones_have_many(cli_120_design):
    designed, naive_file = judge(load_campaign(RIDESHARE)), judge(load_campaign(NAIVE))
    # rideshare_120.toml on the nominal release: no pair within 100 m, all separable at 24 h
    assert designed["violating_pairs"] == 0 and designed["smallest_margin"] > 0.0
    # rideshare_120_naive.toml (all along the axis at 1.5 m/s, 60 s apart): 1617 of 7260 pairs
    # violate (1138 close approaches, 737 not separable, 13 recontacts), as README's table says
    assert (naive_file["violating_pairs"], naive_file["close_approach_pairs"], naive_file["separability_lost_pairs"],
            naive_file["recontact_pairs"]) == (1617, 1138, 737, 13)
    d = cli_120_design["design"]
    assert d["designed"]["violating_pairs"] == 0 and d["margin"] == 2.0
    # the naive sequence of the design's own release span (9.96 h, all at 2.40 m/s): 291 pairs. (The
    # design of rideshare_120_naive.toml, the one the example holds, has the same span and naive.)
    assert d["naive"]["violating_pairs"] == 291 > d["designed"]["violating_pairs"]
    assert d["naive"]["release_span_s"] == pytest.approx(d["designed"]["release_span_s"])


def test_the_120_satellite_design_is_reported_infeasible_at_its_sigma_level(cli_120_design):
    """Under the dispersions the dispensers cannot hold 120 satellites 3.09 sigma apart at the
    identification time (52 fit): the design says so, names every pair below the level, and is the
    best max-min ladder: every pair at 1.21 sigma or more (the old ladder: 0.30), the largest
    probability of a pair losing separability 0.110 (the old ladder's 0.31), 7.9 pairs expected to
    lose it (12.1), against 565 for rideshare_120_naive.toml (closed form,
    :func:`safesep.campaign.separation.pair_separation`; README's table has the Monte Carlo's)."""
    d = cli_120_design["design"]
    f, sep = d["feasibility"], d["designed"]["separation"]
    assert f["status"] == "infeasible" and f["satellites_fitting_at_required_level"] == 52
    assert f["required_level"] == pytest.approx(3.0902, abs=1e-4) and f["ladder_level"] == pytest.approx(1.21, abs=0.01)
    assert len(f["pairs_below"]) == sep["pairs_below_level"] == 221
    assert all(row[2] < f["required_level"] for row in f["pairs_below"])
    assert sep["smallest_level"] == pytest.approx(1.21, abs=0.01) and sep["largest_p_lost"] < 0.111
    assert sep["expected_pairs_lost"] < 8.0 < 500.0 < judge(load_campaign(NAIVE))["separation"]["expected_pairs_lost"]
    assert d["naive"]["separation"]["pairs_below_level"] > 10 * sep["pairs_below_level"]


def test_the_infeasible_design_says_what_would_make_it_feasible(cli_120_design, tmp_path):
    """The design's advice (:func:`safesep.campaign.sequence.feasibility_advice`): the largest
    spring-speed error (1 sigma) at which the ladder holds all 120 satellites at 3.09 sigma, 0.38 %
    (the file's 2 %); no attitude error does with the spring's 2 % (not even none); 52 fit as now.
    Checked on the ladder built again from a campaign file with that error (its whitened rows and
    floors made anew): it fits there and not at 2 % more."""
    from safesep.campaign.ladder import all_fit
    from safesep.campaign.summary import campaign_text
    from safesep.campaign.sequence import feasibility_advice, ladder_at, ladder_schedule

    a = cli_120_design["design"]["feasibility"]["advice"]
    assert a["satellites_fitting_now"] == 52 == cli_120_design["design"]["feasibility"]["satellites_fitting_at_required_level"]
    assert a["largest_speed_sigma_all_fit"] == pytest.approx(0.00376, abs=1e-5) and a["speed_sigma_now"] == 0.02
    assert a["largest_attitude_sigma_arcsec_all_fit"] is None and a["attitude_sigma_arcsec_now"] == 1800.0
    naive = load_campaign(NAIVE)
    _, _, _, ladder = ladder_schedule(naive, cli_120_design["design"]["margin"])
    assert feasibility_advice(naive, ladder) == pytest.approx(a)
    text = NAIVE.read_text(encoding="utf-8")
    assert text.count("sigma_f1 = 0.02 ") == 1
    for factor, fits in ((1.0, True), (1.02, False)):
        path = tmp_path / f"advice_{factor}.toml"
        path.write_text(text.replace("sigma_f1 = 0.02 ", f"sigma_f1 = {factor * a['largest_speed_sigma_all_fit']!r} "),
                        encoding="utf-8")
        lad, _ = ladder_at(load_campaign(path), ladder["times"], ladder["margin"])
        assert all_fit(lad, a["required_level"]) is fits, factor
    lines = [x for x in campaign_text(cli_120_design).splitlines() if "to be feasible" in x or x.startswith("  as now")]
    assert lines == ["  to be feasible: a spring-speed error of at most 0.0038 (1 sigma; now 0.02, the attitude as now) "
                     "holds all 120 satellites at 3.09 sigma",
                     "  to be feasible: no attitude error (1 sigma; now 1800 arcsec, the spring speed as now) holds all "
                     "120 satellites at 3.09 sigma, not even none",
                     "  as now: 52 of the 120 satellites fit at 3.09 sigma"]
    from safesep.report.campaign import campaign_report_html

    html = campaign_report_html(load_campaign(RIDESHARE), json.loads(json.dumps(cli_120_design)))
    assert ("spring-speed error (1 sigma) at most 0.0038 (now 0.0200);\nattitude error (1 sigma) none does "
            "(now 1800 arcsec);\nas now 52 fit.") in html


def test_the_example_holds_the_design_of_the_naive_file():
    """rideshare_120.toml is what rideshare_120.py writes: the design of rideshare_120_naive.toml."""
    d = design_sequence(load_campaign(NAIVE))
    assert d.designed["violating_pairs"] == 0 and d.naive["violating_pairs"] == 291
    plan = load_campaign(RIDESHARE).plan
    assert np.max(np.abs(np.array(d.release_t_s) - plan.release_t_s)) <= file_rounding_s
    dv = np.array(d.dv_m_s)[:, None] * np.array(d.directions_rtn)
    assert np.max(np.abs(dv - np.array(plan.dv_rtn_m_s))) <= file_rounding_m_s
    campaign = load_campaign(RIDESHARE)
    assert all(lo - 1e-12 <= v <= hi + 1e-12 for v, (lo, hi) in zip(d.dv_m_s, _ranges(campaign)))


def _ranges(campaign):
    from safesep.campaign.sequence import speed_ranges

    return speed_ranges(campaign)


# --- (d) input errors: one line naming the field, exit status 2 ---------------------------------


BAD_INPUTS = [
    ("dv_min_m_s = 1.5\ndv_max_m_s = 2.5", "dv_min_m_s = 0.0\ndv_max_m_s = 2.5",
     "[[campaign.dispenser]] entry 1 (ISIPOD 3U): dv_min_m_s = 0.0 m/s: must be in (0, 20] m/s"),
    ("dv_min_m_s = 1.5\ndv_max_m_s = 2.5", "dv_min_m_s = 1.5\ndv_max_m_s = 25.0",
     "[[campaign.dispenser]] entry 1 (ISIPOD 3U): dv_max_m_s = 25.0 m/s: must be in (0, 20] m/s"),
    ("dv_min_m_s = 1.5\ndv_max_m_s = 2.5", "dv_min_m_s = 2.5\ndv_max_m_s = 1.5",
     "dispenser 'ISIPOD 3U': dv_max_m_s = 1.5 m/s: must be >= dv_min_m_s = 2.5 m/s"),
    ('dispenser = "ISIPOD 3U"', 'dispenser = "ISIPOD 9U"',
     "[[deployed]] entry 1 (3U-001): dispenser = 'ISIPOD 9U': must name a [[campaign.dispenser]] entry"),
    ("dv_m_s = {dv1}", "dv_m_s = 3.0000",
     "[[deployed]] entry 1 (3U-001): dv_m_s = 3 m/s: must be in [1.5, 2.5] m/s (what dispenser 'ISIPOD 3U' offers)"),
    ('dispenser = "ISIPOD 3U"\ndv_m_s = {dv1}\n', 'dispenser = "separation ring"\n',  # flies [deployer] dv_m_s
     "[[deployed]] entry 1 (3U-001): dv_m_s (default [deployer] dv_m_s = 1.5 m/s): must be in [0.3, 1] m/s"),
    ("screening_sigma = 5.0", "screening_sigma = 20.0", "[campaign]: screening_sigma = 20.0: must be in [0.5, 10]"),
    ("close_pairs = 10", "close_pairs = 0", "[campaign]: close_pairs = 0: must be in [1, 1000]"),
    ("design_max_probability = 1e-3", "design_max_probability = 0.7",
     "[campaign]: design_max_probability = 0.7: must be in (0, 0.5]"),
    ("resolve_distance_m = 500.0", "resolve_distance_m = 50.0",
     "campaign.resolve_distance_m = 50 m: must be >= the minimum distance 100 m"),
    ("od_sigma_rtn_m = [30.0, 200.0, 30.0]", "od_sigma_rtn_m = [30.0, 200.0]",
     "campaign.od_sigma_rtn_m = [30.0, 200.0]: must be three numbers in (0, 1e6] m"),
]


@pytest.mark.parametrize("old,new,message", BAD_INPUTS, ids=[m.split(":")[0 if "=" in m.split(":")[0] else 1][:40]
                                                             for _, _, m in BAD_INPUTS])
def test_bad_rideshare_input_is_one_line_naming_the_field(subset_path, tmp_path, old, new, message):
    text = subset_path.read_text(encoding="utf-8")
    old = old.replace("{dv1}", re.search(r"\ndv_m_s = ([0-9.]+)\n", text).group(1))  # entry 1's designed speed
    assert old in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(old, new, 1), encoding="utf-8")
    report = tmp_path / "report.html"
    code, out, err = run_cli("campaign", bad, "--samples", 10, "--json", "--report", report)
    assert code == 2 and out == "" and not report.exists()
    assert len(err.strip().splitlines()) == 1 and message in err, err
    assert "bad.toml" in err  # the file is named


# --- (e) the output README's campaign section documents -----------------------------------------


#: The keys of ``--json``'s ``screening`` and ``design`` (a sequence of 13 satellites and more)
#: as README's "Rideshare-scale campaigns" documents them.
SCREENING_KEYS = {"method", "distance_m", "separability_m", "envelope", "pairs", "cleared_count",
                  "distance_cleared_count", "open_count", "cleared_columns", "cleared", "open_columns", "open"}
ENVELOPE_KEYS = {"sigma", "dv_box_rtn_m_s", "burn_box_rtn_m_s", "drag_halfwidth_m"}
DESIGN_KEYS = {"method", "release_t_s", "directions_rtn", "dv_m_s", "margin", "naive", "designed", "candidates",
               "feasibility"}
JUDGE_KEYS = {"violating_pairs", "close_approach_pairs", "separability_lost_pairs", "carrier_returns",
              "recontact_pairs", "smallest_margin", "release_span_s", "separation", "rn_separation"}
SEPARATION_KEYS = {"max_probability_per_pair", "required_level", "smallest_level", "pairs_below_level",
                   "largest_p_lost", "largest_p_lost_pair", "expected_pairs_lost"}
RN_KEYS = {"required_level", "pairs_near", "near_m", "pairs_below_level", "smallest_level", "smallest_level_pair",
           "largest_p_below", "unproven_pairs"}
FEASIBILITY_KEYS = {"status", "required_level", "max_probability_per_pair", "ladder_level", "satellites", "why",
                    "pairs_below", "advice"}
ADVICE_KEYS = {"satellites", "satellites_fitting_now", "required_level", "speed_sigma_now", "largest_speed_sigma_all_fit",
               "attitude_sigma_arcsec_now", "largest_attitude_sigma_arcsec_all_fit"}
CLOSE_PAIR_KEYS = {"pair", "bodies", "min_distance_3d_m", "min_distance_3d_mc_m", "probabilities",
                   "collision_probability", "conjunction_pc"}


def test_json_of_the_120_satellite_example_has_the_documented_keys(cli_120_design):
    s = cli_120_design
    assert {"schedule", "settings", "pairs", "close_pairs", "screening", "campaign", "monte_carlo", "design"} <= set(s)
    scr = s["screening"]
    assert set(scr) == SCREENING_KEYS and set(scr["envelope"]) == ENVELOPE_KEYS
    assert scr["pairs"] == len(s["pairs"]) == 120 * 121 // 2
    assert scr["cleared_count"] == len(scr["cleared"]) == sum(p["cleared"] for p in s["pairs"])
    assert scr["open_count"] == len(scr["open"]) == scr["pairs"] - scr["cleared_count"]
    assert scr["cleared_count"] > scr["pairs"] // 2  # most of the 7 260 pairs never come close
    assert len(s["close_pairs"]) == 10 and all(CLOSE_PAIR_KEYS <= set(p) for p in s["close_pairs"])
    for p in s["close_pairs"]:  # issue 32's library: the 2-D Pc with its validity test, not a bare number
        pc = p["conjunction_pc"]
        assert pc["available"] and isinstance(pc["pc_2d_valid"], bool) and pc["recommendation"]
        assert pc["pc_2d_valid"] or pc["pc_2d_invalid_because"]
    d = s["design"]
    assert set(d) == DESIGN_KEYS and JUDGE_KEYS <= set(d["naive"]) and JUDGE_KEYS <= set(d["designed"])
    assert set(d["designed"]["separation"]) == SEPARATION_KEYS and FEASIBILITY_KEYS <= set(d["feasibility"])
    assert set(d["designed"]["rn_separation"]) == set(d["naive"]["rn_separation"]) == RN_KEYS
    assert set(d["feasibility"]["advice"]) == ADVICE_KEYS
    assert len(d["release_t_s"]) == len(d["dv_m_s"]) == len(d["directions_rtn"]) == 120
    assert s["monte_carlo"]["samples"] == 100 and s["monte_carlo"]["resolve_distance_m"] == scr["distance_m"] == 500.0


def test_text_shows_the_screening_and_the_two_sequences(subset_path):
    code, out, err = run_cli("campaign", subset_path, "--samples", 50, "--design")
    assert code == 0, err
    assert "21 bodies, 210 pairs; 50 samples" in out
    assert "pairs cleared with a proof" in out and "the 10 closest pairs:" in out
    assert "naive and designed sequences, nominal release" in out
    row = next(line for line in out.splitlines() if line.strip().startswith("violating pairs"))
    naive, designed = (int(x) for x in row.split()[-2:])
    assert designed == 0 < naive


def test_no_screen_gives_the_same_numbers_without_a_screening(subset_path):
    runs = [json.loads(run_cli("campaign", subset_path, "--samples", 60, "--json", *extra)[1])
            for extra in ((), ("--no-screen",))]
    assert runs[0]["screening"] is not None and runs[1]["screening"] is None
    assert all(p["cleared"] is None for p in runs[1]["pairs"])
    assert [p["probabilities"] for p in runs[0]["pairs"]] == [p["probabilities"] for p in runs[1]["pairs"]]
    assert [p["min_distance_3d_mc_m"] for p in runs[0]["pairs"]] == [p["min_distance_3d_mc_m"] for p in runs[1]["pairs"]]
    assert runs[0]["campaign"] == runs[1]["campaign"]


def test_report_page_has_the_pair_map_the_proofs_and_both_sequences(subset_path, tmp_path):
    page = tmp_path / "rideshare.html"
    code, out, err = run_cli("campaign", subset_path, "--samples", 50, "--design", "--json", "--report", page)
    assert code == 0, err
    s, html = json.loads(out), page.read_text(encoding="utf-8")
    cleared = s["screening"]["cleared"]
    assert html.count("data:image/png;base64,") == 4  # timeline, R-N at the passes, pair map (21 bodies), sequence
    assert "The pair map" in html and f"Every cleared pair with its proof ({len(cleared)})" in html
    a, b, d3, along, sep = cleared[-1]
    assert f"<td>{a}</td>" in html and f"<td>{b}</td>" in html
    assert "Naive and designed sequences side by side" in html


# --- (f) separability at its sigma level (the design's along-track separation under the dispersions) ----


#: The closed form of :mod:`safesep.campaign.separation` is the first-order (linear Gaussian) model of
#: the Monte Carlo's draws: Eq. (23)'s f [eps] dv product and the attitude's second order are left
#: out; on these releases they move the mean and the standard deviation by under 2 % of sigma.
linearisation_fraction = 0.02
#: Standard errors of a Monte Carlo mean / standard deviation / frequency allowed (5: a false alarm
#: about once in 10^6 runs of a deterministic seed, i.e. a tolerance, not a coin).
standard_errors = 5.0
DISPERSED_SAMPLES = 4000


def naive_subset(count, tmp_path, replace=None):
    """The first ``count`` entries of rideshare_120_naive.toml (``replace``: (old, new) in its header)."""
    path = subset_file(NAIVE, count, tmp_path / f"naive_{count}.toml")
    if replace is not None:
        text = path.read_text(encoding="utf-8")
        assert replace[0] in text
        path.write_text(text.replace(*replace, 1), encoding="utf-8")
    return path


def signed_separations(campaign, samples, seed):
    """Per pair the Monte Carlo's signed mean along-track separation [m] (P, S) at the identification time."""
    from safesep.campaign.pairs import along_track_separation_m, body_events, pair_list, pair_segments

    plan = campaign.plan
    inputs = draw_inputs(campaign, seed, 0, samples)
    hist = body_events(plan, inputs)
    u_id = plan.u_of_t(plan.identification_t_s)
    return np.array([along_track_separation_m(pair_segments(plan, inputs, i, j, hist), u_id)
                     for i, j in pair_list(len(campaign.sats) + 1)])


@pytest.mark.parametrize("which", ["naive", "designed"])
def test_separation_in_closed_form_is_the_monte_carlos(which, subset, tmp_path):
    """Mean, standard deviation and probability of lost separability of every pair, closed form
    against the Monte Carlo's draws (the same samples the campaign Monte Carlo takes)."""
    from safesep.campaign.separation import pair_separation

    c = subset if which == "designed" else load_campaign(naive_subset(SUBSET_SATS, tmp_path))
    s = pair_separation(c)
    a = signed_separations(c, DISPERSED_SAMPLES, SEED)
    n = DISPERSED_SAMPLES
    mean_err = np.abs(a.mean(axis=1) - s["mu_m"]) / s["sigma_m"]
    std_err = np.abs(a.std(axis=1) / s["sigma_m"] - 1.0)
    assert np.all(mean_err <= standard_errors / np.sqrt(n) + linearisation_fraction), np.max(mean_err)
    assert np.all(std_err <= standard_errors / np.sqrt(2 * n) + linearisation_fraction), np.max(std_err)
    p_mc = np.mean(np.abs(a) < c.separability_m(), axis=1)
    p = s["p_lost"]
    assert np.all(np.abs(p_mc - p) <= standard_errors * np.sqrt(p * (1 - p) / n) + linearisation_fraction * 0.4)
    if which == "naive":  # the naive sequence loses separability: the comparison has probabilities to compare
        assert np.count_nonzero(p > 0.01) >= 20 and np.count_nonzero(p_mc > 0.01) >= 20


@pytest.fixture(scope="module")
def small_design(tmp_path_factory):
    """The sequence designed for the first 8 satellites of rideshare_120_naive.toml (8 ISIPOD 3U)."""
    c = load_campaign(naive_subset(8, tmp_path_factory.mktemp("small")))
    return c, design_sequence(c)


def old_ladder_spacing(campaign, d):
    """The design ``d`` with each side's along-track parts in the old ladder's steps: from the side's
    fastest, down by 2 separability_m / (3 t_id) each (its smallest step, the nominal separability
    at the identification time t_id after the first release only), each at its fastest spring with
    the rest cross-track (the old ladder's rule); the same release times and cross-track signs."""
    from safesep.campaign.sequence import speed_ranges

    dv = np.array(d.dv_m_s)[:, None] * np.array(d.directions_rtn)
    plan = campaign.with_schedule(d.release_t_s, d.directions_rtn, d.dv_m_s).plan
    step = 2.0 * campaign.separability_m() / (3.0 * (plan.identification_t_s - plan.release_t_s[0]))
    top = speed_ranges(campaign)[:, 1]
    out = dv.copy()
    for sign in (-1.0, 1.0):
        side = np.nonzero(np.sign(dv[:, 1]) == sign)[0]
        side = side[np.argsort(-np.abs(dv[side, 1]), kind="stable")]
        for k, j in enumerate(side):
            x = abs(dv[side[0], 1]) - k * step
            out[j] = [0.0, sign * x, np.copysign(np.sqrt(top[j] ** 2 - x * x), dv[j, 2] or 1.0)]
    speeds = np.linalg.norm(out, axis=1)
    return campaign.with_schedule(d.release_t_s, out / speeds[:, None], speeds)


def test_designed_sequence_is_separable_at_its_sigma_level(small_design):
    """Every pair of the designed sequence (stage pairs too) is separable at the identification time
    by the required k sigma (P <= [campaign] design_max_probability, default 1e-3: k = 3.09), no pair
    violates a limit nominally, and the Monte Carlo on the same releases loses no pair's separability."""
    from safesep.campaign.separation import pair_separation, required_level

    c, d = small_design
    designed = c.with_schedule(d.release_t_s, d.directions_rtn, d.dv_m_s)
    k_req = required_level(c.settings.design_max_probability)
    assert k_req == pytest.approx(3.0902, abs=1e-4) and d.feasibility["status"] == "feasible"
    s = pair_separation(designed)
    assert np.all(s["level"] >= k_req) and np.all(s["p_lost"] <= c.settings.design_max_probability)
    assert d.designed["violating_pairs"] == 0 and d.designed["separation"]["pairs_below_level"] == 0
    assert all(lo - 1e-12 <= v <= hi + 1e-12 for v, (lo, hi) in zip(d.dv_m_s, _ranges(c)))
    mc = run_campaign_mc(designed, samples=SAMPLES, seed=SEED)
    assert mc.campaign["separability_lost"].count == 0 and mc.campaign["close_approach"].count == 0


def test_the_old_ladder_spacing_fails_the_sigma_level(small_design):
    """The same releases with the old ladder's steps of drift (0.012 m/s of along-track speed here,
    below one standard deviation of a pair's along-track ejection error): nominally separable, but
    pairs below the required level, and the Monte Carlo loses them in most samples."""
    from safesep.campaign.separation import pair_separation, required_level

    c, d = small_design
    old = old_ladder_spacing(c, d)
    judged = judge(old)
    assert judged["separability_lost_pairs"] == 0  # nominally every pair is separable: the old ladder's claim
    s = pair_separation(old)
    below = np.count_nonzero(s["level"] < required_level(c.settings.design_max_probability))
    assert below == judged["separation"]["pairs_below_level"] >= 6  # at least the 3 neighbours on each side
    mc = run_campaign_mc(old, samples=SAMPLES, seed=SEED)
    assert mc.campaign["separability_lost"].estimate > 0.5


def test_infeasible_design_names_its_pairs_and_why(subset_path, tmp_path):
    """With a spring-speed dispersion of 10 % (1 sigma) the dispensers cannot separate 20 satellites
    at 3.09 sigma: the design says so, lists every pair below the level (worst first), and the
    text says INFEASIBLE in one line; the design is still the best it can do (max-min level)."""
    from safesep.campaign.separation import pair_separation

    path = tmp_path / "loose.toml"
    path.write_text(subset_path.read_text(encoding="utf-8").replace("sigma_f1 = 0.02", "sigma_f1 = 0.1", 1),
                    encoding="utf-8")
    c = load_campaign(path)
    d = design_sequence(c)
    f = d.feasibility
    assert f["status"] == "infeasible" and f["ladder_level"] < f["required_level"]
    assert f"of the {SUBSET_SATS} satellites on ladders 3.09 sigma apart" in f["why"]
    assert 0 < f["satellites_fitting_at_required_level"] < SUBSET_SATS
    s = pair_separation(c.with_schedule(d.release_t_s, d.directions_rtn, d.dv_m_s))
    levels = [row[2] for row in f["pairs_below"]]
    assert len(levels) == np.count_nonzero(s["level"] < f["required_level"]) == d.designed["separation"][
        "pairs_below_level"] > 0
    assert levels == sorted(levels) and f["pairs_below_columns"][:3] == ["body", "body", "level"]
    code, out, err = run_cli("campaign", path, "--samples", 20, "--design")
    assert code == 0, err
    line = [x for x in out.splitlines() if "INFEASIBLE" in x]
    assert len(line) == 1 and line[0].startswith("design INFEASIBLE: the dispensers' along-track speeds hold")
