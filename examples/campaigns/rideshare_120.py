"""Writes the rideshare example of issue 34: 120 satellites from one upper stage, as two campaign
files that differ only in their release sequence.

- ``rideshare_120_naive.toml``: the naive sequence, every satellite ejected along the dispenser
  axis (against the flight direction) at the same speed, 60 s apart: all with the same drift.
- ``rideshare_120.toml``: the designed sequence, ``safesep campaign rideshare_120_naive.toml
  --design``'s times, directions and spring speeds (:func:`safesep.campaign.sequence.design_sequence`).

Run ``.venv/bin/python examples/campaigns/rideshare_120.py`` to write both again; a test checks
that ``rideshare_120.toml`` holds the design of the naive file.

The manifest: 120 spacecraft, 3U to 16U CubeSats and six microsatellites, in the dispensers of
public user's guides. Masses are typical of each class (the CubeSat Design Specification Rev. 14.1
caps a 3U at 6 kg, a 6U at 12 kg, a 12U at 24 kg); the drag area of each is its mean projected
area, a quarter of its surface (Cauchy's theorem for a convex body tumbling at random), from the
CDS envelopes (3U 100 x 100 x 340.5 mm, 6U 100 x 226.3 x 366 mm, 12U 226.3 x 226.3 x 366 mm, 16U
226.3 x 226.3 x 454 mm); the hard body is that envelope. The dispensers and their spring speeds
(``[[campaign.dispenser]]``) carry their sources in the file.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
NAIVE = HERE / "rideshare_120_naive.toml"
DESIGNED = HERE / "rideshare_120.toml"

#: (count, class, mass range [kg], box [m], dispenser): the manifest's classes.
CLASSES = (
    (36, "3U", (3.6, 5.4), (0.1, 0.1, 0.3405), "ISIPOD 3U"),
    (18, "3U", (3.6, 5.4), (0.1, 0.1, 0.3405), "P-POD Mk III"),
    (12, "3U", (3.6, 5.4), (0.1, 0.1, 0.3405), "NRCSD"),
    (24, "6U", (8.0, 12.0), (0.1, 0.2263, 0.366), "EXOpod 6U"),
    (14, "12U", (16.0, 22.0), (0.2263, 0.2263, 0.366), "EXOpod 12U"),
    (10, "16U", (22.0, 30.0), (0.2263, 0.2263, 0.454), "EXOpod 16U"),
    (6, "micro", (60.0, 150.0), (0.6, 0.6, 0.8), "separation ring"),
)

DISPENSERS = (
    ("ISIPOD 3U", 1.5, 2.5, "ISIS ISIPOD 3U (QuadPack family): 1.5-2.5 m/s, as compiled in cubesat-specs 0.2.0 "
                            "(data/deployers.json, JuliusPinsker/cubesat-specs@070c598) from ISIS's data"),
    ("P-POD Mk III", 1.5, 2.0, "Cal Poly P-POD Mk III Rev. E User Guide (CP-PPODUG-1.0-1): exit speed about 2.0 m/s "
                               "for a 4 kg payload; about 1.6 m/s (HumSat P-POD page); range as compiled in "
                               "cubesat-specs 0.2.0"),
    ("NRCSD", 0.5, 2.0, "NanoRacks CubeSat Deployer IDD (NR-NRCSD-S0003) section 4.1.6, deployment velocity "
                        "0.5-2.0 m/s as compiled in cubesat-specs 0.2.0"),
    ("EXOpod 6U", 1.2, 2.4, "Exolaunch EXOpod 6U: 1.2-2.4 m/s, customizable, as compiled in cubesat-specs 0.2.0 "
                            "(from the EXOpod user manual); the dispenser of SpaceX Transporter missions"),
    ("EXOpod 12U", 1.2, 2.4, "Exolaunch EXOpod 12U: 1.2-2.4 m/s, as compiled in cubesat-specs 0.2.0"),
    ("EXOpod 16U", 1.2, 2.4, "Exolaunch EXOpod 16U: taken as the 12U's range (assumed: no public figure found)"),
    ("separation ring", 0.3, 1.0, "SpaceX Rideshare Payload User's Guide (October 2022) section 2.4: a payload "
                                  "targets 0.3-1.0 m/s; CubeSats in dispensers may go faster; the fastest first"),
)

HEADER = '''# A rideshare upper stage releases 120 spacecraft (issue 34): 3U to 16U CubeSats in public
# dispensers and six microsatellites on separation rings, 525 km sun-synchronous orbit. Written by
# examples/campaigns/rideshare_120.py ({what}). Units are in the key names.
# Sources: the dispensers' spring speeds are in [[campaign.dispenser]]; the stage is a Falcon 9
# second stage in round public figures (3.66 m diameter, about 12.6 m long, about 4 t dry: assumed);
# the dispersions below are assumptions (no dispenser publishes its speed repeatability).
name = "Rideshare: 120 spacecraft from one upper stage, 525 km SSO ({what})"
epoch = "2026-03-01T00:00:00.000"

[carrier]                      # the upper stage after its last burn
name = "stage"
altitude_m = 525000.0
inclination_deg = 97.5         # sun-synchronous at 525 km
eccentricity = 0.0
raan_deg = 0.0
argp_deg = 0.0                 # undefined for e = 0; 0 by convention
u_epoch_deg = 0.0
mass_kg = 4000.0               # dry stage with the dispenser plates (assumed)
area_m2 = 25.0                 # mean projected area of a 3.66 m x 12.6 m cylinder, a quarter of its surface
drag_coefficient = 2.2
object_id = "STAGE"

[deployer]
dv_m_s = 1.5                   # a spring speed; each entry gives its own
error_fraction = 0.1
u1_deg = 0.0                   # first release at the ascending node

[errors]
sigma_f1 = 0.02                # spring speed, 1 sigma (assumed)
sigma_f2 = 0.02                # (no stage burn between the releases)
attitude_sigma_arcsec = 1800.0 # 0.5 deg per axis: the stage's pointing and the dispenser's alignment (assumed)
delta_b_sigma_fraction = 0.2

[drag]
enabled = true
density_kg_m3 = 6e-13          # ~525 km, moderate solar activity

[montecarlo]
samples = 10000
seed = 34
chunk_size = 2500

[hard_body]
carrier_m = [3.66, 3.66, 12.6]
deployed_m = [0.1, 0.1, 0.3405]

[campaign]
window_h = 24.0                # every pair followed for a day after the last release
identification_h = 24.0
min_distance_m = 100.0         # smallest 3-D distance of any pair
resolve_distance_m = 500.0     # minimum distances resolved below 500 m; the screening clears pairs proven beyond
separability_m = 2000.0        # mean along-track distance at which the radar tells two objects apart (assumed)
axis_rtn = [0.0, -1.0, 0.0]    # dispenser axis: against the flight direction
max_off_axis_deg = 180.0       # the stage slews between releases: any direction
spacing_min_s = 20.0
spacing_max_s = 600.0
screening_sigma = 5.0          # the screening's envelope: 5 sigma in speed, attitude and B
design_max_probability = 1e-3  # --design: each pair separable at the identification time but with P <= 0.1 % (3.09 sigma)
close_pairs = 10
od_sigma_rtn_m = [30.0, 200.0, 30.0]  # orbit determination after the first passes, 1 sigma (assumed)
'''


def manifest():
    """The 120 entries: (name, class, mass, area, box, dispenser), deterministic."""
    out = []
    counters = {}
    for count, cls, (m_lo, m_hi), box, disp in CLASSES:
        for k in range(count):
            counters[cls] = counters.get(cls, 0) + 1
            mass = m_lo + (m_hi - m_lo) * ((7 * k) % count) / max(1, count - 1)
            a, b, c = box
            area = (a * b + b * c + a * c) / 2.0  # a quarter of the surface 2 (ab + bc + ca)
            out.append((f"{cls}-{counters[cls]:03d}", cls, round(mass, 2), round(area, 4), box, disp))
    return out


def dispenser_table():
    lines = []
    for name, lo, hi, src in DISPENSERS:
        lines += ["", "[[campaign.dispenser]]", f'name = "{name}"', f"dv_min_m_s = {lo}", f"dv_max_m_s = {hi}",
                  f'source = "{src}"']
    return "\n".join(lines) + "\n"


def entries(schedule):
    """[[deployed]] entries with ``schedule``: per entry (release_time_s, direction (3,), dv_m_s)."""
    lines = []
    for (name, cls, mass, area, box, disp), (t, d, v) in zip(manifest(), schedule):
        lines += ["", "[[deployed]]", f'name = "{name}"', f"mass_kg = {mass}", f"area_m2 = {area}",
                  "drag_coefficient = 2.2", f'object_id = "{name}"', f"hard_body_m = [{box[0]}, {box[1]}, {box[2]}]",
                  f'dispenser = "{disp}"', f"dv_m_s = {v:.4f}",
                  f"direction_rtn = [{d[0]:.6f}, {d[1]:.6f}, {d[2]:.6f}]", f"release_time_s = {t:.1f}"]
    return "\n".join(lines) + "\n"


def naive_schedule():
    """Every satellite along the axis at 1.5 m/s (a speed every CubeSat dispenser offers; the rings
    their fastest, 1.0 m/s), 60 s apart."""
    out = []
    for k, (_, cls, *_rest) in enumerate(manifest()):
        out.append((60.0 * k, (0.0, -1.0, 0.0), 1.0 if cls == "micro" else 1.5))
    return out


def main():
    NAIVE.write_text(HEADER.format(what="naive sequence") + dispenser_table() + entries(naive_schedule()),
                     encoding="utf-8")
    if "--naive-only" in sys.argv:
        return
    from safesep.api import design_sequence, load_campaign

    d = design_sequence(load_campaign(NAIVE))
    sched = list(zip(d.release_t_s, d.directions_rtn, d.dv_m_s))
    order = {name: k for k, name in enumerate(s[0] for s in manifest())}
    assert list(order) == [s.name for s in load_campaign(NAIVE).sats]
    DESIGNED.write_text(HEADER.format(what="designed sequence") + dispenser_table() + entries(sched), encoding="utf-8")


if __name__ == "__main__":
    main()
