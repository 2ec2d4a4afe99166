"""Rideshare-scale campaign benchmark (issue 34): the 120-satellite example
(examples/campaigns/rideshare_120.toml, 7 260 pairs with the stage), 10^4 samples, designed
sequence, screening on, against the unscreened Monte Carlo in the same run.

Prints, all measured in this run:

1. ``safesep campaign rideshare_120.toml --samples N --design --json`` as a user runs it (a child
   process: imports, loading, screening with every proof, the Monte Carlo, the close pairs' full
   geometry and Pc, the sequence design beside the naive one): wall and CPU time (target of issue
   34: at most 60 s wall on the 2-core machine), the pairs screened out, the pairs left open, the
   close pairs, the violating pairs of the naive and the designed sequences, and the Monte Carlo's
   whole-campaign probabilities;
2. the Monte Carlo alone, screened against unscreened, in this process (compiled code loaded
   first): on a subset of the first ``--subset`` satellites at the same samples, and on all 120
   satellites at ``--full-samples`` samples; wall and CPU time and their ratio, and that both
   give the same counts pair for pair;
3. with ``--compare FILE ...``: the Monte Carlo of each campaign file (and of the example) at the same
   samples and seed, and its separability at the identification time: the pairs that lose it in at
   least one sample, the worst pair and its probability (95 % interval), the expected number of
   pairs losing it per sample, beside the closed form of :mod:`safesep.campaign.separation`, and its
   close approaches: the pairs with one in at least one sample, the worst pair and its probability,
   beside the R-N levels of :mod:`safesep.campaign.rnseparation` (e.g.
   ``--compare examples/campaigns/rideshare_120_naive.toml old.toml``, old.toml the example before
   the sigma ladder: ``git show ea5f00c:examples/campaigns/rideshare_120.toml > old.toml``);
4. the load average before and after (the machine is shared: the CPU times are the comparable numbers).

Run: ``nice .venv/bin/python benchmarks/bench_rideshare.py [--samples N] [--subset K] [--full-samples M]
[--compare FILE ...]``.
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from safesep.campaign.montecarlo import run_campaign_mc
from safesep.campaign.plan import load_campaign
from safesep.campaign.screening import screen_pairs
from safesep.campaign.judgement import judge

ROOT = Path(__file__).resolve().parents[1]
RIDESHARE = ROOT / "examples" / "campaigns" / "rideshare_120.toml"
NAIVE = ROOT / "examples" / "campaigns" / "rideshare_120_naive.toml"


def subset_file(src, count, dst):
    """``src`` with its first ``count`` [[deployed]] entries (as tests/test_rideshare.py)."""
    head, *entries = src.read_text(encoding="utf-8").split("\n[[deployed]]\n")
    dst.write_text(head + "".join("\n[[deployed]]\n" + e for e in entries[:count]), encoding="utf-8")
    return dst


def timed(fn):
    """(wall [s], CPU [s] of this process, all threads, result)."""
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w, time.process_time() - c, out


def child_cli(argv):
    """Wall and CPU time [s] (user + system of the child) and the parsed JSON of a ``safesep`` run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    w = time.perf_counter()
    proc = subprocess.run([str(Path(sys.executable).with_name("safesep")), *map(str, argv)], capture_output=True,
                          text=True, check=False)
    wall = time.perf_counter() - w
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"safesep failed ({proc.returncode}): {proc.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, json.loads(proc.stdout)


def pair_counts(result):
    return [({k: v.count for k, v in p["probabilities"].items()}, p["min_distance_3d_m"]) for p in result.pairs]


def compare(campaign, samples, seed):
    """The screened and the unscreened Monte Carlo of ``campaign``: times, ratio, same counts."""
    w_scr, c_scr, scr = timed(lambda: screen_pairs(campaign))
    w_on, c_on, on = timed(lambda: run_campaign_mc(campaign, samples=samples, seed=seed, screening=scr))
    w_off, c_off, off = timed(lambda: run_campaign_mc(campaign, samples=samples, seed=seed, screening=False))
    return {"satellites": len(campaign.sats), "pairs": len(on.pairs), "samples": samples,
            "pairs_cleared": int(scr.cleared.sum()), "pairs_distance_cleared": int(scr.distance_cleared.sum()),
            "screening_wall_s": round(w_scr, 2), "screening_cpu_s": round(c_scr, 2),
            "screened_mc_wall_s": round(w_on, 2), "screened_mc_cpu_s": round(c_on, 2),
            "unscreened_mc_wall_s": round(w_off, 2), "unscreened_mc_cpu_s": round(c_off, 2),
            "ratio_cpu_unscreened_to_screened_incl_screening": round(c_off / (c_on + c_scr), 2),
            "ratio_wall_unscreened_to_screened_incl_screening": round(w_off / (w_on + w_scr), 2),
            "same_counts_pair_for_pair": pair_counts(on) == pair_counts(off)}


def mc_violations(summary):
    """The pairs with a violation in some sample of the Monte Carlo (a close approach, lost
    separability, or a satellite passing the stage: :func:`safesep.campaign.montecarlo.any_violation`'s
    events) and the pair most often separability-lost."""
    def bad(p):
        pr = p["probabilities"]
        return (pr["close_approach"]["count"] + pr["separability_lost"]["count"]
                + (pr["along_track_pass"]["count"] if p["bodies"][0] == 0 else 0)) > 0

    pairs = summary["pairs"]
    worst = max(pairs, key=lambda p: p["probabilities"]["separability_lost"]["count"])
    return {"pairs_violating_in_some_sample": sum(bad(p) for p in pairs),
            "pairs_close_approach_in_some_sample": sum(p["probabilities"]["close_approach"]["count"] > 0 for p in pairs),
            "pairs_separability_lost_in_some_sample": sum(p["probabilities"]["separability_lost"]["count"] > 0
                                                          for p in pairs),
            "most_separability_lost": [worst["pair"], worst["probabilities"]["separability_lost"]["estimate"]]}


def separability(path, samples, seed):
    """The Monte Carlo's separability of campaign file ``path`` against the closed form (item 3)."""
    from safesep.campaign.separation import pair_separation

    campaign = load_campaign(path)
    wall, cpu, r = timed(lambda: run_campaign_mc(campaign, samples=samples, seed=seed))
    counts = [p["probabilities"]["separability_lost"].count for p in r.pairs]
    worst = max(range(len(counts)), key=counts.__getitem__)
    close = [p["probabilities"]["close_approach"].count for p in r.pairs]
    worst_close = max(range(len(close)), key=close.__getitem__)
    closed = pair_separation(campaign)
    level = judge(campaign)["separation"]
    return {"file": str(path), "samples": samples, "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
            "pairs_separability_lost_in_some_sample": sum(c > 0 for c in counts),
            "worst_pair": r.pairs[worst]["pair"],
            "worst_pair_p_separability_lost": r.pairs[worst]["probabilities"]["separability_lost"].to_dict(),
            "expected_pairs_lost_per_sample_mc": round(sum(counts) / samples, 3),
            "expected_pairs_lost_per_sample_closed_form": round(float(closed["p_lost"].sum()), 3),
            "worst_pair_p_closed_form": round(float(closed["p_lost"].max()), 4),
            "smallest_level_closed_form": round(level["smallest_level"], 3),
            "pairs_below_required_level": level["pairs_below_level"],
            "pairs_close_approach_in_some_sample": sum(c > 0 for c in close),
            "worst_close_approach_pair": r.pairs[worst_close]["pair"],
            "worst_pair_p_close_approach": r.pairs[worst_close]["probabilities"]["close_approach"].to_dict(),
            "rn_separation_closed_form": judge(campaign)["rn_separation"],
            "campaign_probabilities": {k: round(v.estimate, 4) for k, v in r.campaign.items()}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--subset", type=int, default=20)
    ap.add_argument("--full-samples", type=int, default=1_000, help="samples of the 120-satellite unscreened run")
    ap.add_argument("--compare", nargs="*", default=[], help="campaign files whose separability to measure")
    args = ap.parse_args()
    out = {"load_average_before": [round(x, 2) for x in os.getloadavg()], "cpus": os.cpu_count()}

    # 1. the command as a user runs it
    wall, cpu, s = child_cli(["campaign", RIDESHARE, "--samples", args.samples, "--design", "--json"])
    scr, d = s["screening"], s["design"]
    naive_file = judge(load_campaign(NAIVE))
    out["command"] = {
        "argv": f"safesep campaign {RIDESHARE.relative_to(ROOT)} --samples {args.samples} --design --json",
        "wall_s": round(wall, 1), "cpu_s": round(cpu, 1), "target_60s_wall_met": wall <= 60.0,
        "satellites": len(s["bodies"]) - 1, "pairs": scr["pairs"], "pairs_cleared_with_proof": scr["cleared_count"],
        "pairs_distance_cleared_separation_computed": scr["distance_cleared_count"] - scr["cleared_count"],
        "pairs_in_full": scr["open_count"] - scr["distance_cleared_count"] + scr["cleared_count"],
        "close_pairs": [{"pair": p["pair"], "nominal_min_3d_m": round(p["min_distance_3d_m"], 1),
                         "mc_min_3d_m": p["min_distance_3d_mc_m"]["min"],
                         "p_close_approach": p["probabilities"]["close_approach"]["estimate"]} for p in s["close_pairs"]],
        "violating_pairs_designed": d["designed"]["violating_pairs"],
        "violating_pairs_naive_same_span": d["naive"]["violating_pairs"],
        "naive_same_span": d["naive"]["schedule"],
        "violating_pairs_naive_file": naive_file["violating_pairs"],
        "feasibility": {k: v for k, v in d["feasibility"].items() if k not in ("pairs_below", "pairs_below_columns")},
        "separation_designed": d["designed"]["separation"], "separation_naive_same_span": d["naive"]["separation"],
        "campaign_probabilities": {k: round(v["estimate"], 4) for k, v in s["campaign"].items()},
        **mc_violations(s)}

    # 2. the Monte Carlo alone, screened against unscreened
    seed = s["monte_carlo"]["seed"]
    with tempfile.TemporaryDirectory() as tmp:
        sub = load_campaign(subset_file(RIDESHARE, args.subset, Path(tmp) / "subset.toml"))
        run_campaign_mc(sub, samples=200, seed=1)  # compiled code loaded outside the timings
        out["subset"] = compare(sub, args.samples, seed)
    out["all_120"] = compare(load_campaign(RIDESHARE), args.full_samples, seed)
    if args.compare:
        out["separability"] = [separability(Path(f), args.samples, seed) for f in [RIDESHARE, *args.compare]]
    out["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
