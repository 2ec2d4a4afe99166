"""safesep's public entry point: everything a user imports comes from here.

>>> from safesep.api import design_separation
>>> design_separation().k_admissible
[1, 3]
"""

from .constants import MU_EARTH_M3_S2, R_EARTH_M, J2_EARTH, ARCSEC_RAD, DEG_RAD, SECONDS_PER_DAY
from .errors import SafesepError, InputError, InfeasibleDesignError
from .orbit import CarrierOrbit
from .kepler import keplerian_to_cartesian, cartesian_to_keplerian, solve_kepler, wrap_pi
from .roe import (roe_from_keplerian, roe_from_cartesian, roe_to_rtn, rtn_to_roe,
                  propagate_keplerian, rtn_basis)
from .impulses import (impulse_roe_change, impulse_from_roe_change, single_impulse_relations,
                       double_impulse_chi, double_impulse_general, double_impulse_kpi)
from .drag import ballistic_drag_coefficient, drag_scale_m, drag_roe_m
from .mission import Mission, default_mission, load_mission, mission_from_dict
from .design import Design, Check, design_separation, carrier_orbit, delta_b_m2_kg
from .safety import min_rn_distance, nearest_tn_crossing, within_camera_fov, radar_separable
from .propagation import (ForceModel, ReleaseStates, propagate_release, find_time_of_argument_of_latitude,
                          argument_of_latitude, force_model, check_lifetime, carrier_mean_elements,
                          carrier_initial_state, trajectory_minima)
from .meanelements import (mean_to_osculating, osculating_to_mean, mean_elements_from_cartesian,
                           cartesian_from_mean_elements, mean_roe_from_cartesian, j2_secular_rates)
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
    "min_rn_distance", "nearest_tn_crossing", "within_camera_fov", "radar_separable",
    "ForceModel", "ReleaseStates", "propagate_release", "find_time_of_argument_of_latitude",
    "argument_of_latitude", "force_model", "check_lifetime", "carrier_mean_elements", "carrier_initial_state",
    "trajectory_minima",
    "mean_to_osculating", "osculating_to_mean", "mean_elements_from_cartesian", "cartesian_from_mean_elements",
    "mean_roe_from_cartesian", "j2_secular_rates",
    "status",
]
