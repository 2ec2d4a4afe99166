"""The epoch maps: the fast model's propagation between the Monte Carlo's epochs as data, linear
maps of the ROE (not the numerical propagator of the truth model, :mod:`safesep.dynamics.propagation`).

Each sample's dimensional ROE [m] at the two epochs are affine in its executed impulses
v1 (release, at u1) and v2 (second maneuver, at u2) [m/s] and its differential ballistic
coefficient dB [m^2/kg]:

    x(E2)  = release_to_e2 v1 + impulse_e2 v2 + dB drag_e2
    x(E24) = e2_to_e24 (release_to_e2 v1 + impulse_e2 v2) + dB drag_e24

This is the hook for other dynamics: a J2 state transition matrix (Koenig et al. 2017)
gives ``release_to_e2 = Phi(u2, u1) Gamma(u1)`` and ``e2_to_e24 = Phi(E24, E2)``, and its
drag offsets per unit dB; pass such an :class:`EpochMaps` as ``Model.epoch_maps``. The
ROE stay affine in p (the second impulse is), so the exact p sweep still holds. The
default, :func:`keplerian_epoch_maps`, is the paper's: Eq. (3) for the impulses, Eq. (2)
between them, Eqs. (24)-(25) for drag from the release on. (The nearest T-N crossing
before the second maneuver is the Keplerian-with-drag closed form of
:mod:`safesep.physics.crossing` whatever the propagation.)

>>> p = keplerian_epoch_maps(1.103173e-3, 0.0, 3 * np.pi, 3 * np.pi + 95.0, 0.5)
>>> p.release_to_e2.shape, p.e2_to_e24.shape, p.drag_e24.shape
((6, 3), (6, 6), (6,))
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..physics.drag import drag_roe_m
from ..physics.impulses import impulse_roe_change
from ..physics.roe import propagate_keplerian

__all__ = ["EpochMaps", "keplerian_epoch_maps", "apply_epoch_maps"]


class EpochMaps(NamedTuple):
    """Linear maps between the epochs (see the module text); lengths in metres."""

    release_to_e2: np.ndarray  # (6, 3) [m per m/s]
    impulse_e2: np.ndarray  # (6, 3) [m per m/s]
    drag_e2: np.ndarray  # (6,) [m per m^2/kg]
    e2_to_e24: np.ndarray  # (6, 6) [-]
    drag_e24: np.ndarray  # (6,) [m per m^2/kg]

    def to_list(self):
        """Plain nested lists (for fingerprints and JSON)."""
        return [np.asarray(m, dtype=float).tolist() for m in self]


def _drag_offset(drag_m_per_delta_b, u_rad, u0_rad):
    out = np.zeros(6)
    out[:2] = drag_roe_m(drag_m_per_delta_b, u_rad, u0_rad)  # Eqs. (24)-(25): a da, a dlambda
    return out


def keplerian_epoch_maps(n_rad_s, u1_rad, u2_rad, ue_rad, drag_m_per_delta_b) -> EpochMaps:
    """The paper's propagation: Eq. (3) impulses at u1 and u2, Keplerian Eq. (2) between
    the epochs, differential drag Eqs. (24)-(25) from u0 = u1 with scale
    ``drag_m_per_delta_b`` dB [m]. Angles are the carrier's mean argument of latitude."""
    gamma1 = impulse_roe_change(np.eye(3), u1_rad, n_rad_s)
    return EpochMaps(
        release_to_e2=np.ascontiguousarray(propagate_keplerian(gamma1, u1_rad, u2_rad)),
        impulse_e2=np.ascontiguousarray(impulse_roe_change(np.eye(3), u2_rad, n_rad_s)),
        drag_e2=_drag_offset(drag_m_per_delta_b, u2_rad, u1_rad),
        e2_to_e24=np.ascontiguousarray(propagate_keplerian(np.eye(6), u2_rad, ue_rad)),
        drag_e24=_drag_offset(drag_m_per_delta_b, ue_rad, u1_rad),
    )


def apply_epoch_maps(prop: EpochMaps, v1, v2, delta_b):
    """ROE [m] ``(6, ...)`` at E2 and at E24 of executed impulses ``v1``, ``v2``
    ``(3, ...)`` [m/s] and ``delta_b`` [m^2/kg] (numpy; the kernel loops the same sums)."""
    v1, v2 = np.asarray(v1, dtype=float), np.asarray(v2, dtype=float)
    x2k = np.tensordot(prop.release_to_e2, v1, 1) + np.tensordot(prop.impulse_e2, v2, 1)
    db = np.asarray(delta_b, dtype=float)
    x2 = x2k + np.multiply.outer(prop.drag_e2, db)
    x24 = np.tensordot(prop.e2_to_e24, x2k, 1) + np.multiply.outer(prop.drag_e24, db)
    return x2, x24
