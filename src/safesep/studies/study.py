"""A study: what is computed once per mission and handed to every analysis.

The design (Eqs. 11-22), the Monte Carlo model (its propagation between the epochs and its
thresholds), the p grid of Table 3, the sample count and the seed, and the same for the
mission without differential drag (the paper's Figure 4 case); on first use, the mission's
truth model (:attr:`Study.truth_model`: the carrier state, the burn-2 search, the NRLMSIS field
fit) and its propagated releases (:attr:`Study.truth`, each release propagated once). Every run of
a report (:mod:`safesep.studies.pipeline`, :mod:`safesep.report.sections`,
:mod:`safesep.studies.acceptance.evidence`, the safety case, the Fidelity and failure-mode sections) takes a
:class:`Study` instead of designing the mission or building its truth model again.

>>> s = Study.from_mission(samples=2000, seed=3)
>>> s.design.k, s.samples, s.seed, s.p_grid.size, s.no_drag.model.drag_m_per_delta_b
(3, 2000, 3, 121, 0.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..mission.design import Design, design_separation
from ..mission.schema import Mission
from ..mission.files import default_mission
from ..engine.model import Model
from ..engine.sweep import mission_p_grid

__all__ = ["Case", "Study"]


@dataclass(frozen=True)
class Case:
    """One mission with its design and Monte Carlo model, computed once."""

    mission: Mission
    design: Design
    model: Model

    @classmethod
    def from_mission(cls, mission: Mission) -> "Case":
        design = design_separation(mission)
        return cls(mission, design, Model.from_mission(mission, design))


@dataclass(frozen=True)
class Study:
    """A mission's case and its drag-free twin, the p grid [m/s], the samples and the seed."""

    case: Case
    no_drag: Case
    p_grid: np.ndarray
    samples: int
    seed: int

    @property
    def mission(self) -> Mission:
        return self.case.mission

    @property
    def design(self) -> Design:
        return self.case.design

    @property
    def model(self) -> Model:
        return self.case.model

    @cached_property
    def truth_model(self):
        """The mission's truth model (:class:`safesep.truth.nonlinear.NonlinearModel`, J2 + drag, at
        the mission's p, on the study's design), built on first use and once."""
        from ..truth.nonlinear import NonlinearModel  # here: the truth model loads the propagator

        return NonlinearModel.from_mission(self.mission, "j2+drag", design=self.design)

    @cached_property
    def truth(self):
        """The study's releases on its truth model (:class:`safesep.truth.engine.TruthRuns`: samples
        0.. of the study's seed with the mission's camera, each propagated once at the safety
        case's settings, :data:`safesep.truth.nonlinear.SAFETY_CASE`)."""
        from ..truth.engine import TruthRuns
        from .acceptance.safetycase import camera_window_s

        return TruthRuns(self.mission, self.truth_model, self.seed, camera_window_s(self.mission),
                         float(self.mission.camera.detection_range_m))

    @classmethod
    def from_mission(cls, mission: Mission | None = None, *, samples=None, seed=None, p_grid=None) -> "Study":
        """The study of ``mission`` (default: BIROS/AVANTI); ``samples``, ``seed`` and
        ``p_grid`` default to the mission's ``[montecarlo]`` settings."""
        mission = default_mission() if mission is None else mission
        mc = mission.montecarlo
        grid = mission_p_grid(mission) if p_grid is None else np.asarray(p_grid, dtype=float)
        return cls(Case.from_mission(mission), Case.from_mission(mission.replace(drag={"enabled": False})),
                   grid, mc.samples if samples is None else int(samples), mc.seed if seed is None else int(seed))
