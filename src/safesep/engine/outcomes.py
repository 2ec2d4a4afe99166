"""The one definition of the Monte Carlo model's outcomes (SPEC, "Per-sample outcomes").

Every engine (the compiled kernel, the numpy reference, a nonlinear propagator, a rare-event
estimator) produces, per sample, the fields of :data:`ENGINE_FIELDS` in this order: the
per-sample outputs :data:`SAMPLE_FIELDS` and the sweep slopes :data:`SLOPE_FIELDS`.
Everything downstream (event counts, summaries, the p sweep, per-sample files) is computed
from those rows by the functions here, so an engine cannot count an event differently.
An engine declares the fields it writes and :func:`check_layout` compares them at import.

>>> ENGINE_FIELDS.index("ada_e2"), len(EVENTS), QUANTITIES[-1]
(3, 7, 'min_rn_e2_near_zero_ada')
>>> check_layout(("f1",), ("f2",), "a test engine")
Traceback (most recent call last):
...
safesep.engine.outcomes.LayoutError: a test engine: fields ('f1',) do not match ('f2',)
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from ..mission.events import THRESHOLDS, Thresholds, engine_events, flag

__all__ = ["SAMPLE_FIELDS", "SAMPLE_UNITS", "SLOPE_FIELDS", "ENGINE_FIELDS", "EVENTS", "SWEEP_EVENTS",
           "SWEEP_DEFS", "QUANTITIES", "ENGINE_UNITS", "THRESHOLDS", "Thresholds", "event_flags", "event_flag_dict",
           "quantity_values",
           "LayoutError", "check_layout", "ADA_NEAR_ZERO_M", "KERNEL_PARAMS",
           "KernelParams", "sweep_affine", "near_zero_ada", "QUANTITY_LAYOUT"]

#: Per-sample outputs (per-sample files, the subsample) and their units.
SAMPLE_UNITS = {
    "f1": "-", "f2": "-", "delta_b": "m^2/kg",
    "ada_e2": "m", "adlambda_e2": "m", "adex_e2": "m", "adey_e2": "m", "adix_e2": "m", "adiy_e2": "m",
    "ade_e2": "m", "adi_e2": "m", "ada_e24": "m", "adlambda_e24": "m", "min_rn_e2": "m", "tn_crossing": "m",
}
SAMPLE_FIELDS = tuple(SAMPLE_UNITS)

#: d/d|p| [m per m/s] of want * a da at E2 and of want * a dlambda at E24: each sample's ROE
#: are affine in p, which makes the p sweep exact (Table 3).
SLOPE_FIELDS = ("slope_ada_e2", "slope_adlambda_e24")

#: Rows every engine writes, in this order; they are also the per-sample files' fields (the
#: slopes stay with the samples, so that a file gives each sample's outcomes at any p).
ENGINE_FIELDS = SAMPLE_FIELDS + SLOPE_FIELDS

#: Units of :data:`ENGINE_FIELDS`.
ENGINE_UNITS = {**SAMPLE_UNITS, **{f: "m/(m/s)" for f in SLOPE_FIELDS}}

#: |a da| band [m] within which a sample counts as "a da about 0" (Figure 8).
ADA_NEAR_ZERO_M = 10.0

#: Per-sample events of the linear engine, in the order of :func:`event_flags`: its name ->
#: definition, from the one table of events (:data:`safesep.mission.events.EVENT_TABLE`).
EVENTS = {e.key: e.definition for e in engine_events()}


def event_flags(rows, th: Thresholds):
    """The events of :data:`EVENTS`, in that order, of per-sample ``rows`` (a mapping
    field -> array, the fields of :data:`SAMPLE_FIELDS` [m]). Boolean arrays; NaN never
    triggers an event (:func:`safesep.mission.events.flag` of each entry).

    >>> th = Thresholds(1.0, 5000.0, 50000.0, 596.0, 805.0, 150.0)
    >>> r = dict(ada_e2=np.array([1.0]), adlambda_e24=np.array([4000.0]), ade_e2=np.array([600.0]),
    ...          adi_e2=np.array([400.0]), min_rn_e2=np.array([160.0]), tn_crossing=np.array([np.nan]))
    >>> [int(x[0]) for x in event_flags(r, th)]
    [1, 0, 1, 0, 1, 0, 0]
    """
    return tuple(flag(e, rows, th) for e in engine_events())


def event_flag_dict(rows, th: Thresholds):
    """:func:`event_flags` as a dict event -> bool (N,)."""
    return dict(zip(EVENTS, event_flags(rows, th)))


#: Continuous outcomes summarised [m]: name -> (field, restricted to |a da(E2)| <= band).
_QUANTITY_DEFS = {
    "ada_e2": ("ada_e2", False), "adlambda_e2": ("adlambda_e2", False), "ade_e2": ("ade_e2", False),
    "adi_e2": ("adi_e2", False), "ada_e24": ("ada_e24", False), "adlambda_e24": ("adlambda_e24", False),
    "min_rn_e2": ("min_rn_e2", False), "tn_crossing": ("tn_crossing", False),
    "min_rn_e2_near_zero_ada": ("min_rn_e2", True),
}
QUANTITIES = tuple(_QUANTITY_DEFS)


def near_zero_ada(ada_e2_m, band_m):
    """Samples with |a da(E2)| <= ``band_m`` [m] (Figure 8's "a da about 0"); NaN: no.
    Plain arithmetic: numpy arrays here, scalars in the compiled moments."""
    return abs(ada_e2_m) <= band_m


def quantity_values(rows, band_m=ADA_NEAR_ZERO_M):
    """name -> (values, included) of every quantity of :data:`QUANTITIES`; ``included`` is
    None (every sample) or the samples with |a da(E2)| <= ``band_m`` (Figure 8)."""
    out = {}
    for name, (fld, near) in _QUANTITY_DEFS.items():
        out[name] = (rows[fld], near_zero_ada(rows["ada_e2"], band_m) if near else None)
    return out


#: :data:`QUANTITIES` for the compiled moments that read an engine's rows in place
#: (:func:`safesep.engine.moments.row_block_states`): each one's row of :data:`ENGINE_FIELDS`
#: (Q,) int64, whether it is restricted to |a da(E2)| <= band (Q,) bool, and the row of a da(E2).
QUANTITY_LAYOUT = (np.array([ENGINE_FIELDS.index(fld) for fld, _ in _QUANTITY_DEFS.values()], dtype=np.int64),
                   np.array([near for _, near in _QUANTITY_DEFS.values()], dtype=np.bool_),
                   ENGINE_FIELDS.index("ada_e2"))


#: Sweep events: name -> (value field, slope field, sign, threshold name, threshold sign):
#: the event holds where sign * (value + slope (g - p)) > threshold sign * threshold
#: (each entry's ``sweep`` in :data:`safesep.mission.events.EVENT_TABLE`).
SWEEP_DEFS = {e.key: e.sweep for e in engine_events() if e.sweep is not None}
#: Events whose probability the p sweep gives exactly over a grid of p.
SWEEP_EVENTS = tuple(SWEEP_DEFS)


def sweep_affine(rows, p_m_s, th: Thresholds):
    """event -> (alpha, beta, threshold): the sweep event holds at |p| = g where
    alpha + beta g > threshold (:data:`SWEEP_DEFS`); ``rows`` computed at |p| = ``p_m_s``."""
    out = {}
    for ev, (fld, slope, sign, thr_name, thr_sign) in SWEEP_DEFS.items():
        y = th.want * rows[fld]
        b = rows[slope]
        thr = 0.0 if thr_name is None else thr_sign * getattr(th, thr_name)
        out[ev] = (sign * (y - b * p_m_s), sign * b, thr)
    return out


#: The compiled kernel's parameters (one run at one |p|), read by name in the kernel.
KERNEL_PARAMS = (
    "n_rad_s", "span_rad",  # mean motion; u2 - u1, the interval of the T-N crossing search
    "dv1_r_m_s", "dv1_t_m_s", "dv1_n_m_s",  # commanded release impulse
    "dv2_r_m_s", "dv2_t_m_s", "dv2_n_m_s",  # commanded second impulse (Eq. 19 applied)
    "dv2_t_per_p",  # d dv2_t / d|p| (Eq. 19)
    "want", "drag_m_per_delta_b",
    "release_to_e2", "impulse_e2", "drag_e2", "e2_to_e24", "drag_e24",  # transitions.EpochMaps
)
KernelParams = namedtuple("KernelParams", KERNEL_PARAMS)


class LayoutError(RuntimeError):
    """An engine's declared layout differs from this module's."""


def check_layout(declared, expected, engine):
    """Raise :class:`LayoutError` unless ``declared`` names equal ``expected`` in order."""
    if tuple(declared) != tuple(expected):
        raise LayoutError(f"{engine}: fields {tuple(declared)} do not match {tuple(expected)}")


check_layout([k for k in _QUANTITY_DEFS], QUANTITIES, "outcomes.QUANTITIES")
