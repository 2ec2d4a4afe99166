"""The truth engine: ONE propagator of the Monte Carlo's releases on the nonlinear (truth) model
and ONE result type, whatever reads it (the safety case, the fidelity budget, ``safesep
validate``, the optimizer's confirmation).

A chunk (:func:`truth_chunk`) draws samples start..stop-1 of a seed exactly as the linear
engine does (:func:`safesep.truth.nonlinear.executed_impulses`), propagates both bodies of each
(:func:`propagate`: :func:`safesep.dynamics.propagation.propagate_release`, J2 and drag on each
body with its own B, burn 2 at the carrier's mean u2) at the nodes of
:func:`safesep.physics.pathevents.event_nodes` with the node density, tolerance and lanes of a
:class:`safesep.truth.nonlinear.TruthSettings`, and gives, per sample, every field at once:

- the physical fields of the safety case (:data:`safesep.truth.fields.PHYSICAL_FIELDS`, the
  events of :func:`safesep.truth.fields.trajectory_fields` on the curvilinear trajectory);
- the fidelity budget's rows (:data:`BUDGET_FIELDS`): the linear engine's own per-sample outputs
  of the same draws (``linear_<field>``), both models' six mean ROE at E2 and E24, the
  nonlinear outcomes under the linear engine's names (``ada_e2`` ...: its events count on them,
  :func:`safesep.engine.outcomes.event_flag_dict`), the nearest T-N crossing before burn 2 and
  the trajectory minima (3-D from half a revolution after the release to E24; R-N from E2 and
  from half a revolution), all by the one definition of a minimum
  (:func:`safesep.physics.pathevents.trajectory_minimum`, :mod:`safesep.dynamics.relative`);
- ``status``: THE rule of a failed sample (:func:`safesep.status.failed`): its propagation
  failed (a negative B, a non-finite state, a re-entry, the integrator). A field that a valid
  sample does not have (no T-N crossing before burn 2, e.g. k = 1) is NaN in that field, not a
  failure. A failed sample's fields are NaN and count in no event.

A study propagates each of its releases once (:class:`TruthRuns`): the safety case and the
report's Fidelity section read the same rows.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .. import status
from ..errors import InputError
from ..mission.schema import Mission
from ..engine.executors import run_tasks
from ..engine.montecarlo import simulate
from ..engine.moments import summarise
from ..engine.outcomes import EVENTS, event_flag_dict, quantity_values
from ..engine.stats import Probability
from ..physics.pathcrossings import nearest_tn_crossing
from ..physics.pathevents import guard_after_release_s, trajectory_minimum
from ..physics.safety import min_rn_distance
from .expansion import Expansion
from .fields import PHYSICAL_FIELDS, CameraSetup, _concat, _linear_chunk, _options, _ranges, camera_setup
from .nonlinear import (REFERENCE, ROE_NAMES, SAFETY_CASE, NonlinearModel, TruthSettings, executed_impulses,
                        linear_epochs)
from .releases import (_expanded, _fields, _physical, _propagated, _settings, _trajectory, check_expansion,
                       expansion_of, merge_checks, propagate, truth_fields_of_samples)

__all__ = ["BUDGET_FIELDS", "TruthResult", "TruthRuns", "propagate", "truth_chunk", "truth_fields_of_samples",
           "run_truth", "simulate_nonlinear",
           "run_nonlinear", "NonlinearResult", "DEFAULT_TOL"]

#: The fidelity budget's trajectory fields besides the mean ROE (``<name>_e2``, ``<name>_e24``)
#: and the linear engine's rows (``linear_<field>``).
BUDGET_FIELDS = ("ade_e2", "adi_e2", "min_rn_e2", "tn_crossing", "min_distance_3d", "min_rn_trajectory",
                 "min_rn_trajectory_from_release")

#: The budget's fields that only it reads and that cost time along the trajectory (computed with
#: ``budget``, else NaN).
BUDGET_TRAJECTORY = ("tn_crossing", "min_distance_3d", "min_rn_trajectory_from_release")

#: The safety case's tolerance (:data:`safesep.truth.nonlinear.SAFETY_CASE`), ``run_truth``'s default.
DEFAULT_TOL = SAFETY_CASE.tol

#: Samples times nodes per revolution of a chunk by default (its memory): 512 samples at 32 nodes
#: per revolution, 256 at 64 (the chunking changes no bit of a sample).
CHUNK_NODE_SAMPLES = 16384


def _budget_rows(nm, lin, seed, start, stop, t, states, path, aroe, releases, budget):
    """The fidelity budget's rows of a chunk (the module docstring; NaN where a sample failed).
    Without ``budget`` the trajectory minima and the T-N crossing (:data:`BUDGET_TRAJECTORY`, 9 %
    of a sample's time) are NaN: only the fidelity budget reads them."""
    dv1, dv2, f1, f2, db = releases
    size = stop - start
    lin_out, _ = simulate(lin, seed, start, stop, nm.p_m_s, engine="compiled")  # the linear engine's rows
    x2_lin, x24_lin = linear_epochs(lin, dv1, dv2, db)
    a2, a24 = aroe
    out = {f"linear_{k}": np.array(np.broadcast_to(v, (size,)), dtype=float) for k, v in lin_out.items()}
    for j, name in enumerate(ROE_NAMES):
        out[f"linear_{name}_e2"], out[f"linear_{name}_e24"] = x2_lin[j], x24_lin[j]
    out.update({"f1": f1, "f2": f2, "delta_b": db})
    for j, name in enumerate(ROE_NAMES):
        out[f"{name}_e2"], out[f"{name}_e24"] = a2[j], a24[j]
    out["ade_e2"], out["adi_e2"] = np.hypot(a2[2], a2[3]), np.hypot(a2[4], a2[5])
    out["min_rn_e2"] = min_rn_distance(a2)  # Eq. (26) on the mean ROE at E2
    if budget:
        p, v = path
        guard = guard_after_release_s(lin.n_rad_s)  # the release is no crossing
        out["tn_crossing"] = nearest_tn_crossing(t, p, v, 0.0, nm.t2_s, guard)[0]  # Figure 9, before burn 2
        r_c, v_c, r_d, v_d = states
        half = 0.5 * nm.period_s
        out["min_distance_3d"] = trajectory_minimum(t, r_d - r_c, v_d - v_c, half, nm.te24_s, "3d")[0]
        out["min_rn_trajectory_from_release"] = trajectory_minimum(t, p, v, half, nm.te24_s, "rn")[0]
    else:
        out.update({k: np.full(size, np.nan) for k in BUDGET_TRAJECTORY})
    out["dv1_rtn_m_s"], out["dv2_relative_rtn_m_s"] = dv1, dv2
    return out


def truth_chunk(nm: NonlinearModel, seed, start, stop, settings: TruthSettings = SAFETY_CASE,
                camera: CameraSetup | None = None, nominal=False, keep_trajectory=False, budget=True,
                expansion: Expansion | None = None):
    """Every field of samples start..stop-1 of ``seed`` on the truth model (or, with ``nominal``,
    of the undispersed release): dict of ``(N,)`` arrays (the module docstring); ``camera`` the
    camera of the physical fields (None: their fractions NaN); ``budget``: with the fidelity
    budget's trajectory fields (:data:`BUDGET_TRAJECTORY`, else NaN). With ``keep_trajectory``
    also ``t_s``, the mean ROE at every node ``aroe_t`` (6, N, T) and both bodies' positions.
    ``expansion`` (:func:`expansion_of` the model at ``settings``) carries the releases where it
    holds (with ``budget`` they are also propagated in full for the budget's trajectory fields; with
    ``keep_trajectory`` or ``nominal`` every release is propagated in full)."""
    lin = nm.linear
    if nominal:
        lin = replace(lin, sigma_f1=0.0, sigma_f2=0.0, sigma_att_rad=0.0, delta_b_sigma=0.0)
        start, stop = 0, 1
    releases = executed_impulses(lin, seed, start, stop, nm.p_m_s)
    dv1, dv2, _, _, db = releases
    if expansion is not None and not (nominal or keep_trajectory):
        # the budget's trajectory fields from the releases propagated in full, every other field expanded
        full = _propagated(nm, dv1, dv2, db, replace(settings, expansion=0)) if budget else None
        t, i2, aroe, path, st = _expanded(nm, expansion, dv1, dv2, db, settings, full)
        out = _fields(nm, t, aroe, path, st, camera)
        states = None if full is None else full[2]
        if full is not None:
            path = _trajectory(nm, t, i2, states, full[4])[2]
    else:
        t, i2, states, st, finite = _propagated(nm, dv1, dv2, db, replace(settings, expansion=0))
        out, aroe, aroe_t, path = _physical(nm, t, i2, states, st, finite, camera, keep_trajectory)
    out.update(_budget_rows(nm, lin, seed, start, stop, t, states, path, aroe, releases, budget))
    out["min_rn_trajectory"] = out["rn_min_after_burn2_m"]  # R-N from E2 to E24: the same minimum
    out["status"] = st
    if keep_trajectory:
        out["t_s"], out["aroe_t"] = t, aroe_t
        out["r_carrier_t"], out["r_deployed_t"] = states[0], states[2]
    return out


def simulate_nonlinear(nm: NonlinearModel, seed, start, stop, nominal=False, keep_trajectory=False,
                       settings: TruthSettings = REFERENCE):
    """:func:`truth_chunk` at ``settings`` (default :data:`safesep.truth.nonlinear.REFERENCE`,
    ``safesep validate``'s), without a camera."""
    return truth_chunk(nm, seed, start, stop, settings, None, nominal, keep_trajectory)


def _task(args):
    nm, settings, camera, seed, a, b, with_linear, budget, exp = args
    out = {"truth": truth_chunk(nm, seed, a, b, settings, camera, budget=budget, expansion=exp)}
    if with_linear:
        out["linear"] = _linear_chunk(nm.linear, nm.p_m_s, camera, seed, a, b)
    return out


def _rows(nm, settings, camera, seed, start, stop, chunk, with_linear, workers, scheduler, budget=0):
    """Rows of samples start..stop-1 (and the linear model's physical fields; the budget's
    trajectory fields for the samples below ``budget``): chunks on ``workers`` threads or a Dask
    ``scheduler``; the bits depend on neither."""
    ranges = [(start + a, start + b) for a, b in _ranges(stop - start, chunk)]
    ranges = [r for a, b in ranges for r in ((a, min(b, budget)), (max(a, budget), b)) if r[0] < r[1]]
    exp = expansion_of(nm, settings, workers=workers if scheduler is None else 1)  # fitted once, before the chunks
    tasks = {i: (nm, settings, camera, seed, a, b, with_linear, a < budget, exp) for i, (a, b) in enumerate(ranges)}
    parts = {}
    run_tasks(_task, tasks, parts.__setitem__, workers=workers, scheduler=scheduler)
    rows = _concat([parts[i]["truth"] for i in range(len(tasks))])
    return rows, (_concat([parts[i]["linear"] for i in range(len(tasks))]) if with_linear else None)


def _difference_bound(truth, linear):
    both = (truth["status"] == status.OK) & (linear["status"] == status.OK)
    out = {}
    for k in PHYSICAL_FIELDS[:-1]:
        d = np.abs(truth[k] - linear[k])
        d = np.where(both, d, -1.0)
        i = int(np.argmax(d)) if d.size else 0
        out[k] = {"max_abs": float(d[i]) if d.size and d[i] >= 0.0 else math.nan, "sample": i}
    return out


@dataclass
class TruthResult:
    """A run of the truth engine on samples 0..``samples``-1 of ``seed``: ``rows``, every field of
    :func:`truth_chunk` per sample, at ``settings``; the views ``fields`` (the physical fields,
    :data:`safesep.truth.fields.PHYSICAL_FIELDS`) and ``per_sample`` (all rows); with the linear
    model's physical fields of the same draws (``linear_fields``, the safety case's) their
    ``difference_bound`` ({field: {"max_abs", "sample"}}); the event ``probabilities`` and
    ``summaries`` of the fidelity budget; ``timing`` (wall and CPU seconds)."""

    mission_name: str
    samples: int
    seed: int
    p_m_s: float
    forces: str
    chunk_size: int
    settings: TruthSettings
    model: NonlinearModel
    rows: dict
    camera: CameraSetup | None = None
    linear_fields: dict | None = None
    timing: dict = field(default_factory=dict)
    #: How the releases were carried (:func:`safesep.truth.releases.check_expansion`: the expansion's
    #: counts and its error bound in the run; None: every release propagated in full).
    expansion: dict | None = None

    @property
    def tol(self) -> float:
        return float(self.settings.tol)

    @property
    def fields(self) -> dict:
        return {k: self.rows[k] for k in PHYSICAL_FIELDS}

    @property
    def per_sample(self) -> dict:
        return self.rows

    @property
    def difference_bound(self) -> dict:
        return {} if self.linear_fields is None else _difference_bound(self.fields, self.linear_fields)

    @property
    def probabilities(self) -> dict:
        flags = event_flag_dict(self.rows, self.model.linear.thresholds())
        return {e: Probability.from_counts(int(np.count_nonzero(flags[e])), self.samples) for e in EVENTS}

    @property
    def summaries(self) -> dict:
        out = {}
        for q, (x, inc) in quantity_values(self.rows, self.model.linear.ada_band_m).items():
            out[q] = summarise(x if inc is None else x[inc])
        for q in ("min_distance_3d", "min_rn_trajectory", "min_rn_trajectory_from_release"):
            out[q] = summarise(self.rows[q])
        return out

    def head(self, n) -> "TruthResult":
        """The same run's first n samples (n <= samples)."""
        return self.slice(0, n)

    def slice(self, a, b) -> "TruthResult":
        """The same run's samples a..b-1 of its own (0 <= a <= b <= samples)."""
        take = lambda d: None if d is None else {k: v[..., a:b] for k, v in d.items()}  # noqa: E731
        return replace(self, samples=int(b - a), rows=take(self.rows), linear_fields=take(self.linear_fields))

    def to_dict(self):
        """The run's settings, counts and bounds (JSON-ready; no per-sample arrays, no timing)."""
        cam = self.camera
        return {"mission": self.mission_name, "samples": self.samples, "seed": self.seed, "p_m_s": self.p_m_s,
                "forces": self.forces, "chunk_size": self.chunk_size, "nodes_per_rev": self.settings.nodes_per_rev,
                "tol": self.tol, "burn2_s": self.model.t2_s, "e24_s": self.model.te24_s,
                "camera": None if cam is None else {
                    "window_s": list(cam.window_s), "range_m": cam.range_m,
                    "half_fov_r_deg": math.degrees(cam.half_fov_r_rad),
                    "half_fov_n_deg": math.degrees(cam.half_fov_n_rad), "boresight_t": cam.boresight},
                "failed": int(np.count_nonzero(status.failed(self.rows["status"]))),
                "probabilities": {k: v.to_dict() for k, v in self.probabilities.items()},
                "event_definitions": dict(EVENTS), "summaries_m": self.summaries,
                "difference_bound": self.difference_bound, "expansion": self.expansion}


#: The result of :func:`run_nonlinear`: the one result type of the truth engine.
NonlinearResult = TruthResult


def run_truth(mission: Mission | None = None, *, samples=None, seed=None, p_m_s=None, camera_window_s=None,
              camera_range_m=None, workers=None, scheduler=None, chunk_size=None, tol=None,
              model: NonlinearModel | None = None, linear_fields=None, settings: TruthSettings | None = None,
              start=0, budget=0, linear=True) -> TruthResult:
    """The truth model's fields of the Monte Carlo's releases (J2 + drag on both bodies, burn 2
    at the carrier's mean u2) at ``settings`` (default :data:`safesep.truth.nonlinear.SAFETY_CASE`;
    ``tol`` replaces its tolerance), with the linear model's physical fields on the same draws and
    the bound of their difference. ``workers`` local threads or a Dask ``scheduler`` (address or
    Client); the bits do not depend on them nor on ``chunk_size``. ``model`` a prepared
    :class:`safesep.truth.nonlinear.NonlinearModel`; ``linear_fields`` the run's
    :func:`safesep.truth.fields.linear_physical_fields` when the caller has them (same mission,
    seed, p and camera; not computed again); ``start``: samples start..start+samples-1; the
    samples below ``budget`` (an index) also get the fidelity budget's trajectory fields
    (:data:`BUDGET_TRAJECTORY`, NaN for the others); ``linear=False``: without the linear model's
    fields (``linear_fields`` None: a caller that reads the truth model's alone, the envelope's
    scenarios)."""
    settings = _settings(tol, settings)
    mission, samples, seed, workers, chunk = _options(mission, samples, seed, workers, chunk_size, scheduler,
                                                      CHUNK_NODE_SAMPLES // settings.nodes_per_rev)
    camera = camera_setup(mission, camera_window_s, camera_range_m)
    wall, cpu = time.perf_counter(), time.process_time()
    nm = NonlinearModel.from_mission(mission, "j2+drag", p_m_s) if model is None else model
    setup_s = time.perf_counter() - wall
    if linear_fields is not None and any(np.shape(linear_fields[k]) != (samples,) for k in PHYSICAL_FIELDS):
        raise InputError("linear_fields", "shape", "-", f"the PHYSICAL_FIELDS of the same {samples} samples")
    with_linear = bool(linear) and linear_fields is None
    rows, linear = _rows(nm, settings, camera, seed, int(start), int(start) + samples, chunk, with_linear, workers,
                         scheduler, int(budget))
    exp = expansion_of(nm, settings)
    check = None if exp is None else check_expansion(nm, exp, settings, camera, seed, int(start), rows, int(budget))
    if check is not None and not check["within_contract"]:  # not met in this run: every release in full
        rows, linear = _rows(nm, replace(settings, expansion=0), camera, seed, int(start), int(start) + samples, chunk,
                             with_linear, workers, scheduler, int(budget))
        check["fell_back"] = True
    timing = {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu, "setup_s": setup_s,
              "load_average": os.getloadavg()[0]}
    return TruthResult(mission.name, samples, seed, nm.p_m_s, nm.preset, chunk, settings, nm, rows, camera,
                       linear_fields if linear_fields is not None else linear, timing, check)


def run_nonlinear(mission: Mission | None = None, *, samples=None, seed=None, forces="j2+drag", p_m_s=None,
                  chunk_size=None, workers=1, scheduler=None, model: NonlinearModel | None = None,
                  settings: TruthSettings = REFERENCE) -> TruthResult:
    """The truth engine on ``samples`` releases (the linear engine's, same seed) under the force
    preset ``forces``, at ``settings`` (default :data:`safesep.truth.nonlinear.REFERENCE`), without
    a camera or the linear model's physical fields: the fidelity budget's run. ``workers`` local
    threads or a Dask ``scheduler`` (address or Client); results are bit-identical whatever they
    and ``chunk_size`` are."""
    mission, samples, seed, workers, chunk = _options(mission, samples, seed, workers, chunk_size, scheduler,
                                                      CHUNK_NODE_SAMPLES // settings.nodes_per_rev)
    wall, cpu = time.perf_counter(), time.process_time()
    nm = NonlinearModel.from_mission(mission, forces, p_m_s) if model is None else model
    rows, _ = _rows(nm, settings, None, seed, 0, samples, chunk, False, workers, scheduler, samples)
    timing = {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu}
    return TruthResult(mission.name, samples, seed, nm.p_m_s, nm.preset, chunk, settings, nm, rows, None, None,
                       timing)


class TruthRuns:
    """The truth model of one study (``model``, made once) and its propagated releases, each
    propagated once: :meth:`result` gives samples 0..n-1 of the study's ``seed`` at ``settings``
    with the study's camera, propagating only the samples not yet propagated at those settings
    (a sample's bits depend on neither the chunking nor the other samples: the rows of two runs
    concatenate exactly). The safety case and the report's Fidelity section read it; the first
    ``budget_samples`` releases (the Fidelity section's, set before the safety case runs) get the
    fidelity budget's trajectory fields when they are propagated."""

    def __init__(self, mission: Mission, model: NonlinearModel, seed, camera_window_s=None, camera_range_m=None,
                 settings: TruthSettings = SAFETY_CASE, budget_samples=0):
        self.mission, self.model, self.seed, self.settings = mission, model, int(seed), settings
        self.camera_window_s, self.camera_range_m = camera_window_s, camera_range_m
        self.budget_samples = int(budget_samples)
        self._runs = {}  # settings.key -> (TruthResult of samples 0..N-1, leading samples with the budget's fields)

    def _run(self, start, stop, settings, budget, workers, scheduler, chunk_size):
        return run_truth(self.mission, samples=stop - start, seed=self.seed, camera_window_s=self.camera_window_s,
                         camera_range_m=self.camera_range_m, workers=workers, scheduler=scheduler,
                         chunk_size=chunk_size, model=self.model, settings=settings, start=start, budget=budget)

    def result(self, samples, settings: TruthSettings | None = None, *, budget=0, workers=None, scheduler=None,
               chunk_size=None) -> TruthResult:
        """Samples 0..``samples``-1 at ``settings`` (default the study's, :data:`SAFETY_CASE`), with
        the linear model's physical fields; the first ``budget`` with the fidelity budget's
        trajectory fields (samples propagated before without them, because ``budget_samples`` was
        not set, are propagated again for them)."""
        samples, settings = int(samples), self.settings if settings is None else settings
        budget = min(samples, int(budget))
        have, with_budget = self._runs.get(settings.key, (None, 0))
        done = 0 if have is None else have.samples
        parts = [] if have is None else [have]
        if budget > with_budget and with_budget < done:  # those samples again, with the budget's fields
            redo = self._run(with_budget, min(done, budget), settings, budget, workers, scheduler, chunk_size)
            parts = [have.slice(0, with_budget), redo, have.slice(redo.samples + with_budget, done)]
        if samples > done:
            wanted = max(budget, self.budget_samples)
            parts.append(self._run(done, samples, settings, wanted, workers, scheduler, chunk_size))
        whole = _join([p for p in parts if p.samples])
        with_budget = max(with_budget, min(whole.samples, max(budget, self.budget_samples)))
        self._runs[settings.key] = (whole, with_budget)
        return whole.head(samples)

    def propagated(self, settings: TruthSettings | None = None) -> int:
        """n: releases 0..n-1 propagated at ``settings`` (default the study's); :meth:`result` of n or fewer propagates none."""
        return int(getattr(self._runs.get((settings or self.settings).key, (None,))[0], "samples", 0))


def _join(parts):
    """One result of consecutive runs' results (their samples in order)."""
    if len(parts) == 1:
        return parts[0]
    cat = lambda key: {k: np.concatenate([getattr(p, key)[k] for p in parts], axis=-1)  # noqa: E731
                       for k in getattr(parts[0], key)}
    timing = {k: sum(p.timing.get(k, 0.0) for p in parts) for k in parts[-1].timing}
    return replace(parts[-1], samples=sum(p.samples for p in parts), rows=cat("rows"),
                   linear_fields=cat("linear_fields"), timing=timing,
                   expansion=merge_checks([p.expansion for p in parts]))
