"""The ephemerides of every body of a campaign (issue 25) for a CCSDS OEM: the carrier from the
first release and each satellite from its own, to the end of the campaign window, one segment
per body and per carrier burn, on the two-body orbits of
:func:`safesep.campaign.geometry.kepler_histories` (the reference of the linear model: no J2, no
drag), from the release epoch that ``export`` writes (:func:`safesep.io.export.release_epoch_tai_s`:
the first crossing of u1 after the epoch in ``[deployer] release_revolution``, or the ground
contact's release) and the carrier's RAAN there. The file is written by
:func:`safesep.io.export.write_oem`.

>>> from safesep.campaign.plan import campaign_from_dict
>>> c = campaign_from_dict({"deployed": [{"name": "A", "direction_rtn": [0, -1, 0]}], "campaign": {"window_h": 1.0}})
>>> [(s.object_name, s.tai_s.size) for s in oem_segments(c)]
[('BIROS', 61), ('A', 61)]
"""

from __future__ import annotations

import math

import numpy as np

from ..io.formats.ccsds import OemSegmentData
from ..io.export import release_epoch_tai_s, write_oem
from ..physics.kepler import keplerian_to_cartesian
from .geometry import kepler_at, kepler_histories

__all__ = ["oem_segments", "write_campaign_oem", "OEM_COMMENTS"]

#: What the file holds, said in its header.
OEM_COMMENTS = ("release campaign: every body, the linear model's two-body reference orbits (no J2, no drag), "
                "from the first release (safesep.campaign.oem)",)


def _grid(t0, t1, step):
    k = np.arange(0, math.floor((t1 - t0) / step + 1e-9) + 1)
    t = t0 + k * step
    return t if t[-1] >= t1 - 1e-6 else np.append(t, t1)


def oem_segments(campaign, step_s=None):
    """:class:`safesep.io.formats.ccsds.OemSegmentData` of every body (carrier first), split at its events."""
    from ..dynamics.propagation import carrier_mean_elements

    p, m = campaign.plan, campaign.mission
    step = m.ccsds.oem_step_s if step_s is None else step_s
    t_ref = release_epoch_tai_s(m)
    ids = [m.carrier.object_id] + [s.object_id for s in campaign.sats]
    out = []
    hist_all = kepler_histories(campaign, raan_rad=carrier_mean_elements(m)[3])
    for body, (name, hist) in enumerate(zip(campaign.body_names, hist_all)):
        for k, entry in enumerate(hist):
            t1 = hist[k + 1][0] if k + 1 < len(hist) else p.window_end_t_s
            t = _grid(entry[0], t1, step)
            r, v = keplerian_to_cartesian(np.stack([kepler_at(entry, x) for x in t], axis=1))
            what = "release" if (body and k == 0) else ("first release" if k == 0 else "carrier burn")
            out.append(OemSegmentData(name, ids[body], t_ref + t, r, v,
                                      comments=(f"{name}: from its {what} (state after the impulse), two-body orbit",)))
    return out


def write_campaign_oem(campaign, path, *, force=False, creation_tai_s=None):
    """Write the OEM of every body of ``campaign`` to ``path`` (:func:`safesep.io.export.write_oem`:
    whole or not at all, an existing file only with ``force``); returns the path."""
    return write_oem(path, oem_segments(campaign), campaign.mission, OEM_COMMENTS, force=force,
                     creation_tai_s=creation_tai_s)
