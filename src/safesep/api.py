"""safesep's public entry point: what a user of the library imports, by task. Everything else is
reachable by its module (``safesep.physics.roe``, ``safesep.studies.design.optimize``, ...; the
package map is docs/architecture.md), with no promise that its names stay.

>>> from safesep.api import design_separation
>>> design_separation().k_admissible
[1, 3]
"""

# Errors, per-sample status codes and the constants most calls need.
from .errors import SafesepError, InputError, InfeasibleDesignError
from . import status
from .constants import MU_EARTH_M3_S2, R_EARTH_M, J2_EARTH, DEG_RAD, SECONDS_PER_DAY

__all__ = ["SafesepError", "InputError", "InfeasibleDesignError", "status",
           "MU_EARTH_M3_S2", "R_EARTH_M", "J2_EARTH", "DEG_RAD", "SECONDS_PER_DAY"]

# The paper's equations on arrays (components first, any sample shape; tests/test_shapes.py).
from .physics.orbit import CarrierOrbit  # noqa: E402
from .physics.kepler import keplerian_to_cartesian, cartesian_to_keplerian, solve_kepler, wrap_pi  # noqa: E402
from .physics.roe import (roe_from_keplerian, roe_from_cartesian, roe_to_rtn, rtn_to_roe,  # noqa: E402
                          propagate_keplerian, rtn_basis)
from .physics.impulses import (impulse_roe_change, impulse_from_roe_change, single_impulse_relations,  # noqa: E402
                               double_impulse_chi, double_impulse_general, double_impulse_kpi)
from .physics.drag import ballistic_drag_coefficient, drag_scale_m, drag_roe_m, relative_rtn  # noqa: E402
from .physics.safety import min_rn_distance, camera_fov_limits_m  # noqa: E402
from .physics.execution import reduced_tangential_m_s, executed_impulse  # noqa: E402
from .physics.closest import closest_approach  # noqa: E402
from .physics.pathevents import trajectory_minimum  # noqa: E402
from .physics.timescales import utc_iso_to_tai_s, tai_s_to_utc_iso  # noqa: E402

__all__ += [
    "CarrierOrbit", "keplerian_to_cartesian", "cartesian_to_keplerian", "solve_kepler", "wrap_pi",
    "roe_from_keplerian", "roe_from_cartesian", "roe_to_rtn", "rtn_to_roe", "propagate_keplerian", "rtn_basis",
    "impulse_roe_change", "impulse_from_roe_change", "single_impulse_relations", "double_impulse_chi",
    "double_impulse_general", "double_impulse_kpi", "ballistic_drag_coefficient", "drag_scale_m", "drag_roe_m",
    "relative_rtn", "min_rn_distance", "camera_fov_limits_m", "reduced_tangential_m_s", "executed_impulse",
    "closest_approach", "trajectory_minimum", "utc_iso_to_tai_s", "tai_s_to_utc_iso",
]

# Relative dynamics: the fast model's STMs and mean elements.
from .dynamics.fastdynamics import FastDynamics, fast_dynamics  # noqa: E402
from .dynamics.stm import keplerian_stm, j2_stm, j2_drag_stm, apply_stm  # noqa: E402
from .dynamics.meanelements import (mean_to_osculating, osculating_to_mean, mean_elements_from_cartesian,  # noqa: E402
                                    cartesian_from_mean_elements, mean_roe_from_cartesian)

__all__ += ["FastDynamics", "fast_dynamics", "keplerian_stm", "j2_stm", "j2_drag_stm", "apply_stm",
            "mean_to_osculating", "osculating_to_mean", "mean_elements_from_cartesian", "cartesian_from_mean_elements",
            "mean_roe_from_cartesian"]

# A mission: its file, its events, its carrier (an OPM, a TLE or an OMM) and its atmosphere.
from .mission.schema import Mission  # noqa: E402
from .mission.files import default_mission, load_mission, mission_from_dict  # noqa: E402
from .mission.events import Event, EVENT_TABLE  # noqa: E402
from .io.formats.carrier import carrier_from_opm, carrier_from_tle, carrier_from_omm  # noqa: E402
from .io.formats.spaceweather import space_weather_indices, resolve_atmosphere  # noqa: E402

__all__ += ["Mission", "default_mission", "load_mission", "mission_from_dict", "Event", "EVENT_TABLE",
            "carrier_from_opm", "carrier_from_tle", "carrier_from_omm", "space_weather_indices", "resolve_atmosphere"]

# The design (Eqs. 11-22), its safety horizon under J2, and the design search.
from .mission.design import Design, Check, design_separation  # noqa: E402
from .studies.envelopes.horizon import HorizonResult, safety_horizon  # noqa: E402
from .studies.design.optimize import optimize_design  # noqa: E402
from .studies.design.candidates import OptimizeResult  # noqa: E402
from .studies.design.confirm import optimize_and_confirm  # noqa: E402
from .studies.design.trade import run_trade, TradeResult  # noqa: E402

__all__ += ["Design", "Check", "design_separation", "HorizonResult", "safety_horizon", "optimize_design",
            "OptimizeResult", "optimize_and_confirm", "run_trade", "TradeResult"]

# The Monte Carlo of the fast model, the study made once per mission, rare events.
from .engine.montecarlo import run_montecarlo, MonteCarloResult, parse_p_grid  # noqa: E402
from .studies.study import Study  # noqa: E402
from .studies.pipeline import run_all  # noqa: E402
from .studies.risk.rare import estimate  # noqa: E402
from .studies.risk.collision import collision_probability  # noqa: E402

__all__ += ["run_montecarlo", "MonteCarloResult", "parse_p_grid", "Study", "run_all", "estimate",
            "collision_probability"]

# The truth model: numerical propagation of both bodies, its runs and the fidelity budget.
from .dynamics.forces import ForceModel, force_model  # noqa: E402
from .dynamics.propagation import ReleaseStates, propagate_release, carrier_initial_state  # noqa: E402
from .truth.nonlinear import NonlinearModel  # noqa: E402
from .truth.fields import PHYSICAL_FIELDS, linear_physical_fields  # noqa: E402
from .truth.engine import TruthResult, run_truth  # noqa: E402
from .truth.fidelity import Validation, run_validation  # noqa: E402

__all__ += ["ForceModel", "force_model", "ReleaseStates", "propagate_release", "carrier_initial_state",
            "NonlinearModel", "PHYSICAL_FIELDS", "linear_physical_fields", "TruthResult", "run_truth", "Validation",
            "run_validation"]

# The verdict: the safety case on the truth model, the solar envelope, the failure modes.
from .studies.acceptance.safetycase import safety_case, run_safety_case  # noqa: E402
from .studies.envelopes.envelope import run_envelope, EnvelopeResult  # noqa: E402
from .studies.envelopes.solar import SolarStudy, run_solar_scenarios  # noqa: E402
from .studies.failures.failuremodes import run_failure_modes, FailureModesResult  # noqa: E402
from .studies.failures.recontact import release_recontact  # noqa: E402
from .studies.failures.thirdburn import third_maneuver, ThirdManeuverResult  # noqa: E402
from .report.failuremodes import analyse_failure_modes  # noqa: E402

__all__ += ["safety_case", "run_safety_case", "run_envelope", "EnvelopeResult", "SolarStudy", "run_solar_scenarios",
            "run_failure_modes", "FailureModesResult", "release_recontact", "third_maneuver", "ThirdManeuverResult",
            "analyse_failure_modes"]

# Conjunctions: Pc of two objects at TCA (issue 32), from CDMs or the nominal plan's close approaches.
from .constants import CARA_PC_THRESHOLD  # noqa: E402
from .conjunction.encounter import encounter, covariance_to_inertial  # noqa: E402
from .conjunction.pc2d import pc2d  # noqa: E402
from .conjunction.sdmc import McResult, pc_monte_carlo  # noqa: E402
from .conjunction.nc3d import Nc3D, nc3d  # noqa: E402
from .conjunction.assess import Assessment, assess_conjunction, assess_cdm  # noqa: E402
from .studies.risk.conjunctions import ConjunctionStudy, conjunction_study  # noqa: E402

__all__ += ["CARA_PC_THRESHOLD", "encounter", "covariance_to_inertial", "pc2d", "McResult", "pc_monte_carlo", "Nc3D",
            "nc3d", "Assessment", "assess_conjunction", "assess_cdm", "ConjunctionStudy", "conjunction_study"]

# Release campaigns: several satellites from one carrier (issues 25, 34).
from .campaign.plan import Campaign, campaign_from_dict, load_campaign  # noqa: E402
from .campaign.geometry import pair_geometry  # noqa: E402
from .campaign.montecarlo import run_campaign_mc, CampaignMcResult  # noqa: E402
from .campaign.design import design_campaign, CampaignDesign  # noqa: E402
from .campaign.screening import Screening, screen_pairs  # noqa: E402
from .campaign.sequence import SequenceDesign, design_sequence  # noqa: E402
from .campaign.summary import campaign_summary  # noqa: E402

__all__ += ["Campaign", "campaign_from_dict", "load_campaign", "pair_geometry", "run_campaign_mc", "CampaignMcResult",
            "design_campaign", "CampaignDesign", "Screening", "screen_pairs", "SequenceDesign", "design_sequence",
            "campaign_summary"]

# The operations plan (issue 33): ground contacts, the timeline and formation keeping.
from .dynamics.contacts import Contact, ground_contacts  # noqa: E402
from .operations.plan import OperationsPlan, operations_plan  # noqa: E402

__all__ += ["Contact", "ground_contacts", "OperationsPlan", "operations_plan"]

# Files in and out: CCSDS OPM/OEM (the release plan), OMM, TLE, CDM.
from .io.formats.ccsds import OpmState, OpmError  # noqa: E402
from .io.formats.opm import read_opm  # noqa: E402
from .io.formats.omm import OmmError, read_omm  # noqa: E402
from .io.formats.tle import TleError, ElementSet, tle_elements  # noqa: E402
from .io.formats.cdm import Cdm, CdmError, read_cdm, read_cdm_text  # noqa: E402
from .io.formats.cdmwrite import cdm_text  # noqa: E402
from .io.export import ReleasePlan, release_plan, write_ccsds  # noqa: E402

__all__ += ["OpmState", "OpmError", "read_opm", "OmmError", "read_omm", "TleError", "ElementSet", "tle_elements",
            "Cdm", "CdmError", "read_cdm", "read_cdm_text", "cdm_text", "ReleasePlan", "release_plan", "write_ccsds"]
