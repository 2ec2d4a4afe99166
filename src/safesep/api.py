"""safesep's public entry point: everything a user imports comes from here.

>>> from safesep.api import design_separation
>>> design_separation().k_admissible
[1, 3]
"""

from .constants import MU_EARTH_M3_S2, R_EARTH_M, J2_EARTH, ARCSEC_RAD, DEG_RAD, SECONDS_PER_DAY
from .errors import SafesepError, InputError, InfeasibleDesignError
from .physics.orbit import CarrierOrbit
from .physics.kepler import keplerian_to_cartesian, cartesian_to_keplerian, solve_kepler, wrap_pi
from .physics.roe import (roe_from_keplerian, roe_from_cartesian, roe_to_rtn, rtn_to_roe,
                  propagate_keplerian, rtn_basis)
from .physics.impulses import (impulse_roe_change, impulse_from_roe_change, single_impulse_relations,
                       double_impulse_chi, double_impulse_general, double_impulse_kpi)
from .physics.drag import ballistic_drag_coefficient, drag_scale_m, drag_roe_m
from .mission.schema import Mission
from .mission.files import default_mission, load_mission, mission_from_dict
from .mission.design import Design, Check, design_separation, carrier_orbit, delta_b_m2_kg
from .physics.safety import min_rn_distance, camera_fov_limits_m
from .dynamics.forces import ForceModel, force_model, check_lifetime
from .dynamics.burntime import find_time_of_argument_of_latitude, argument_of_latitude
from .dynamics.propagation import ReleaseStates, propagate_release, carrier_mean_elements, carrier_initial_state
from .dynamics.meanelements import (mean_to_osculating, osculating_to_mean, mean_elements_from_cartesian,
                           cartesian_from_mean_elements, mean_roe_from_cartesian)
from .dynamics.stm import (j2_secular_rates, keplerian_stm, j2_stm, j2_drag_stm, j2_drag_stm_rate, drag_rates_from_paper,
                           apply_stm)
from .dynamics.fastdynamics import FastDynamics, fast_dynamics
from .dynamics.releasearc import mean_impulse_matrix, ReleaseArc, release_arc, mission_arc
from .studies.envelopes.horizon import HorizonResult, safety_horizon
from .truth.nonlinear import NonlinearModel
from .truth.engine import NonlinearResult, run_nonlinear
from .dynamics.relative import distance_minima
from .truth.fidelity import Validation, run_validation, fidelity_summary
from .physics.execution import reduced_tangential_m_s, executed_impulse
from .dynamics.transitions import Propagation, keplerian_propagation
from .engine.rng import draw_dispersions
from .engine.model import Model
from .physics.timescales import utc_iso_to_tai_s, tai_s_to_utc_iso, tai_minus_utc_s
from .io.formats.ccsds import Maneuver, OpmState, OemSegmentData, OpmError
from .io.formats.opm import read_opm
from .io.export import ReleasePlan, release_plan, write_ccsds, resolve_carrier
from .io.formats.carrier import carrier_from_state, carrier_from_opm, carrier_from_tle, carrier_from_omm
from .io.formats.tle import TleError, ElementSet, tle_elements, gcrs_state, MAX_TLE_AGE_DAYS
from .io.formats.omm import OmmError, read_omm
from .studies.design.optimize import optimize_design
from .studies.design.candidates import OptimizeResult
from .studies.design.confirm import confirm_result, optimize_and_confirm
from .studies.acceptance.chance import event_roles, acceptance_status
from .studies.design.trade import run_trade, TradeResult
from .studies.design.designchart import design_chart_data, design_chart_section
from .report.figures_sections import figure_rn_distance_history, figure_design_chart, figure_min_distance
from . import status

__all__ = [
    "MU_EARTH_M3_S2", "R_EARTH_M", "J2_EARTH", "ARCSEC_RAD", "DEG_RAD", "SECONDS_PER_DAY",
    "SafesepError", "InputError", "InfeasibleDesignError",
    "CarrierOrbit",
    "keplerian_to_cartesian", "cartesian_to_keplerian", "solve_kepler", "wrap_pi",
    "roe_from_keplerian", "roe_from_cartesian", "roe_to_rtn", "rtn_to_roe", "propagate_keplerian",
    "rtn_basis",
    "impulse_roe_change", "impulse_from_roe_change", "single_impulse_relations",
    "double_impulse_chi", "double_impulse_general", "double_impulse_kpi",
    "ballistic_drag_coefficient", "drag_scale_m", "drag_roe_m",
    "Mission", "default_mission", "load_mission", "mission_from_dict",
    "Design", "Check", "design_separation", "carrier_orbit", "delta_b_m2_kg",
    "min_rn_distance", "camera_fov_limits_m",
    "ForceModel", "ReleaseStates", "propagate_release", "find_time_of_argument_of_latitude",
    "argument_of_latitude", "force_model", "check_lifetime", "carrier_mean_elements", "carrier_initial_state",
    "distance_minima",
    "mean_to_osculating", "osculating_to_mean", "mean_elements_from_cartesian", "cartesian_from_mean_elements",
    "mean_roe_from_cartesian", "j2_secular_rates",
    "keplerian_stm", "j2_stm", "j2_drag_stm", "j2_drag_stm_rate", "drag_rates_from_paper", "apply_stm",
    "FastDynamics", "fast_dynamics", "mean_impulse_matrix", "ReleaseArc", "release_arc", "mission_arc",
    "HorizonResult", "safety_horizon", "figure_rn_distance_history",
    "NonlinearModel", "NonlinearResult", "run_nonlinear", "Validation", "run_validation", "fidelity_summary",
    "reduced_tangential_m_s", "executed_impulse", "Propagation", "keplerian_propagation", "draw_dispersions",
    "Model",
    "utc_iso_to_tai_s", "tai_s_to_utc_iso", "tai_minus_utc_s",
    "Maneuver", "OpmState", "OemSegmentData", "OpmError", "read_opm",
    "ReleasePlan", "release_plan", "write_ccsds", "resolve_carrier",
    "carrier_from_state", "carrier_from_opm", "carrier_from_tle", "carrier_from_omm", "TleError", "ElementSet",
    "tle_elements", "gcrs_state", "MAX_TLE_AGE_DAYS", "OmmError", "read_omm",
    "optimize_design", "OptimizeResult", "run_trade", "TradeResult",
    "confirm_result", "optimize_and_confirm", "event_roles", "acceptance_status",
    "design_chart_data", "figure_design_chart", "design_chart_section",
    "status",
]

# Rare events and collision probability (issue 15).
from .physics.closest import closest_approach  # noqa: E402
from .physics.drag import relative_rtn  # noqa: E402
from .studies.risk.rare import (estimate, importance_estimate, conditional_estimate, plain_estimate,  # noqa: E402
                   design_point, hard_body_radii_m)
from .studies.risk.collision import collision_probability, report_numbers  # noqa: E402

__all__ += [
    "closest_approach", "relative_rtn",
    "estimate", "importance_estimate", "conditional_estimate", "plain_estimate", "design_point",
    "collision_probability", "hard_body_radii_m", "report_numbers", "figure_min_distance",
]

# The truth-model engine and the events along the trajectory (issue 21).
from .physics.pathevents import trajectory_minimum, window_fractions, trajectory_events, event_nodes  # noqa: E402
from .physics.curvilinear import curvilinear_state  # noqa: E402
from .dynamics.integrators import acceleration  # noqa: E402
from .truth.fields import PHYSICAL_FIELDS, linear_physical_fields, trajectory_fields, camera_setup  # noqa: E402
from .truth.engine import TruthResult, run_truth  # noqa: E402

__all__ += [
    "trajectory_minimum", "window_fractions", "trajectory_events", "event_nodes", "curvilinear_state", "acceleration",
    "PHYSICAL_FIELDS", "TruthResult", "linear_physical_fields", "run_truth", "trajectory_fields", "camera_setup",
]

# The one table of events and the verdict as a safety case (issues 19, 21).
from .mission.events import Event, EVENT_TABLE, EVENT, Thresholds  # noqa: E402
from .studies.acceptance.safetycase import safety_case, run_safety_case, engine_case, thresholds_of  # noqa: E402
from .mission.acceptance import Acceptance, Camera  # noqa: E402

__all__ += ["Event", "EVENT_TABLE", "EVENT", "Thresholds", "safety_case", "run_safety_case", "engine_case",
            "thresholds_of", "Acceptance", "Camera"]

# Release campaigns (issue 25).
from .campaign.plan import Campaign, CampaignPlan, campaign_from_dict, load_campaign  # noqa: E402
from .campaign.pairs import pair_list, pair_segments, min_distance as pair_min_distance  # noqa: E402
from .campaign.geometry import pair_geometry, exact_roe_m  # noqa: E402
from .campaign.montecarlo import run_campaign_mc, CampaignMcResult  # noqa: E402
from .campaign.design import design_campaign, CampaignDesign  # noqa: E402
from .campaign.summary import campaign_summary  # noqa: E402
# Rideshare-scale campaigns (issue 34): screening with proofs, every pair's nominal rows, the N = 100+ sequence.
from .campaign.screening import Screening, screen_pairs, envelope as screening_envelope  # noqa: E402
from .campaign.nominal import nominal_pair_rows, violating_pairs  # noqa: E402
from .campaign.sequence import SequenceDesign, design_sequence  # noqa: E402

__all__ += [
    "Campaign", "CampaignPlan", "campaign_from_dict", "load_campaign", "pair_list", "pair_segments",
    "pair_min_distance", "pair_geometry", "exact_roe_m", "run_campaign_mc", "CampaignMcResult",
    "design_campaign", "CampaignDesign", "campaign_summary", "Screening", "screen_pairs", "screening_envelope",
    "nominal_pair_rows", "violating_pairs", "SequenceDesign", "design_sequence",
]

# A document a board can sign (issue 22).
from .report.agreement import agreement  # noqa: E402
from .mission.advice import check_advice  # noqa: E402
from .io.document import RunContext, document_control, mission_sha256  # noqa: E402
from .mission.inputs import REQUIRED, input_rows, missing_field  # noqa: E402
from .dynamics.propagation import carrier_release_time_s  # noqa: E402

__all__ += [
    "agreement", "check_advice", "RunContext", "document_control", "mission_sha256", "REQUIRED", "input_rows",
    "missing_field", "carrier_release_time_s",
]

# Failure modes, recontact at release and the third maneuver (issue 23).
from .studies.failures.failuremodes import run_failure_modes, FailureModesResult, mode_cases  # noqa: E402
from .studies.failures.recontact import release_recontact  # noqa: E402
from .studies.failures.thirdburn import third_maneuver, plan_double_burn, ThirdManeuverResult  # noqa: E402
from .dynamics.freeflight import propagate_states  # noqa: E402
from .report.failuremodes import analyse_failure_modes  # noqa: E402
from .studies.risk.rarecheck import check_importance  # noqa: E402

__all__ += [
    "run_failure_modes", "FailureModesResult", "mode_cases", "release_recontact", "third_maneuver",
    "plan_double_burn", "ThirdManeuverResult", "propagate_states", "analyse_failure_modes", "check_importance",
]

# The NRLMSIS 2.1 atmosphere (issue 26).
from .physics.atmosphere import msis_density_kg_m3  # noqa: E402
from .dynamics.atmosphere import orbit_averaged_density_kg_m3, geodetic_from_gcrs, msis_density_at_gcrs  # noqa: E402
from .io.formats.spaceweather import space_weather_indices, resolve_atmosphere  # noqa: E402
from .dynamics.atmosphere import fit_msis_field, with_msis_field, density_check  # noqa: E402
from .dynamics.msisfield import MsisField, field_density_kg_m3  # noqa: E402
from .dynamics.forces import model_density_kg_m3  # noqa: E402

__all__ += ["msis_density_kg_m3", "orbit_averaged_density_kg_m3", "geodetic_from_gcrs", "msis_density_at_gcrs",
            "space_weather_indices", "resolve_atmosphere", "fit_msis_field", "with_msis_field", "density_check",
            "MsisField", "field_density_kg_m3", "model_density_kg_m3"]

# Solar-activity scenarios (issue 26): the Monte Carlo per scenario of [solar_scenarios].
from .mission.solar import SolarScenarios, lognormal_nodes  # noqa: E402
from .studies.envelopes.solar import SolarStudy, run_solar_scenarios  # noqa: E402

__all__ += ["SolarScenarios", "lognormal_nodes", "SolarStudy", "run_solar_scenarios"]

# Release windows from ground contacts (issue 26).
from .mission.stations import GroundStation, ContactRelease  # noqa: E402
from .dynamics.contacts import Contact, ground_contacts, carrier_track  # noqa: E402
from .dynamics.contactrelease import resolve_contact_release, release_contact  # noqa: E402
from .dynamics.propagation import carrier_mean_u_rate_rad_s  # noqa: E402
from .io.text.windowstext import windows_dict  # noqa: E402

__all__ += ["GroundStation", "ContactRelease", "Contact", "ground_contacts", "carrier_track",
            "resolve_contact_release", "release_contact", "carrier_mean_u_rate_rad_s", "windows_dict"]

# Conjunction-grade collision probability (issue 32).
from .constants import CARA_PC_THRESHOLD  # noqa: E402
from .conjunction.encounter import Encounter, encounter, covariance_to_inertial, covariance_to_rtn  # noqa: E402
from .conjunction.pc2d import pc2d, pc2d_plane, max_pc_over_scale, pc_against_scale  # noqa: E402
from .conjunction.sdmc import McResult, pc_monte_carlo  # noqa: E402
from .conjunction.nc3d import Nc3D, nc3d  # noqa: E402
from .conjunction.validity import Validity2D, validity_2d  # noqa: E402
from .conjunction.track import Track, covariance_track  # noqa: E402
from .conjunction.assess import Assessment, assess_conjunction, assess_cdm  # noqa: E402
from .io.formats.cdm import Cdm, CdmObject, CdmError, read_cdm, read_cdm_text  # noqa: E402
from .io.formats.cdmwrite import cdm_text  # noqa: E402
from .dynamics.window import propagate_window  # noqa: E402
from .mission.conjunction import ConjunctionSettings  # noqa: E402
from .studies.risk.conjunctions import CloseApproach, ConjunctionStudy, close_approaches, conjunction_study  # noqa: E402

__all__ += ["ConjunctionSettings", "CloseApproach", "ConjunctionStudy", "close_approaches", "conjunction_study",
            "CARA_PC_THRESHOLD", "Encounter", "encounter", "covariance_to_inertial", "covariance_to_rtn", "pc2d",
            "pc2d_plane", "max_pc_over_scale", "pc_against_scale", "McResult", "pc_monte_carlo", "Nc3D", "nc3d",
            "Validity2D", "validity_2d", "Track", "covariance_track", "Assessment", "assess_conjunction", "assess_cdm",
            "Cdm", "CdmObject", "CdmError", "read_cdm", "read_cdm_text", "cdm_text", "propagate_window"]
# The operations plan (issue 33): the timeline in the contacts and formation keeping on the truth model.
from .mission.operations import Operations, check_plan_inputs  # noqa: E402
from .operations.guidance import aim_ada_m, drag_compensation_dv_m_s_per_day  # noqa: E402
from .operations.formation import FormationRun, fly_formation  # noqa: E402
from .operations.plan import OperationsPlan, operations_plan  # noqa: E402
from .dynamics.freeflight import propagate_burns  # noqa: E402

__all__ += ["Operations", "check_plan_inputs", "aim_ada_m", "drag_compensation_dv_m_s_per_day", "FormationRun",
            "fly_formation", "OperationsPlan", "operations_plan", "propagate_burns"]
