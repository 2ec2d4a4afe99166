"""Document control of a report: when and by what it was made (UTC time, safesep version and
source revision, the command line, the mission file's SHA-256, the platform), the samples and
seeds of every section, the waivers with their owner and date, the limitations of the model,
and a sign-off block. ``summary.json["document"]`` holds it; the report prints it beside the
verdict.

>>> ctx = RunContext(argv=["run", "-o", "out dir"])
>>> ctx.command
"safesep run -o 'out dir'"
>>> len(mission_sha256())
64
"""

from __future__ import annotations

import datetime
import hashlib
import platform
import shlex
import subprocess
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy

from .. import __version__
from ..errors import read_user_bytes
from ..mission.files import DEFAULT_MISSION_TOML
from ..mission.schema import MissionError
from ..dynamics.fastdynamics import fast_dynamics
from .invocation import CARRIER_FILES, OVERRIDES

__all__ = ["RunContext", "mission_sha256", "source_revision", "document_control", "limitations", "waivers",
           "SIGN_OFF_ROLES", "platform_versions", "NUMERICAL_LIBRARIES", "document_identifier",
           "run_context_of"]

#: The sign-off block's roles, in order.
SIGN_OFF_ROLES = ("Prepared", "Checked", "Approved")

#: Waiver text key -> (owner key, date key) in [acceptance].
_WAIVER_FIELDS = {"eq22_lower_bound_waiver": ("eq22_lower_bound_waiver_owner", "eq22_lower_bound_waiver_date")}


@dataclass(frozen=True)
class RunContext:
    """How a run was asked for: the command line's arguments (after ``safesep``), the mission
    file (None: the built-in mission) and the mission fields the command line set
    (dotted key -> value)."""

    argv: list = field(default_factory=list)
    mission_path: str | None = None
    command_line_values: dict = field(default_factory=dict)

    @property
    def command(self):
        return shlex.join(["safesep", *map(str, self.argv)])


#: The numerical libraries whose versions the document control lists (the installed ones; a
#: missing optional one is "not installed"): the array and linear algebra, the compilers of the
#: kernels, the integrator, the atmosphere, the orbit and time libraries, the schema, the figures.
NUMERICAL_LIBRARIES = ("numpy", "scipy", "numba", "llvmlite", "heyoka", "pymsis", "sgp4", "skyfield",
                       "astropy-iers-data", "pydantic", "matplotlib", "dask")


def platform_versions() -> dict:
    """The platform (system, Python) and the version of every library of
    :data:`NUMERICAL_LIBRARIES` (from the installed packages' metadata).

    >>> v = platform_versions()
    >>> v["numpy"] == numpy.__version__, "heyoka" in v["libraries"]
    (True, True)
    """
    from importlib.metadata import PackageNotFoundError, version

    libs = {}
    for name in NUMERICAL_LIBRARIES:
        try:
            libs[name] = version(name)
        except PackageNotFoundError:
            libs[name] = "not installed"
    return {"system": platform.platform(), "python": platform.python_version(), "numpy": numpy.__version__,
            "libraries": libs}


def mission_sha256(path=None) -> str:
    """SHA-256 (hex) of a file's bytes: the mission file (the built-in TOML when ``path`` is None) or an OPM
    (the bytes read before, for a pipe: :func:`safesep.errors.read_user_bytes`)."""
    if path is None:
        data = resources.files("safesep").joinpath("data", DEFAULT_MISSION_TOML).read_bytes()
    else:
        data = read_user_bytes(path, "mission", MissionError)
    return hashlib.sha256(data).hexdigest()


def source_revision(version):
    """``git describe --always --dirty --tags`` of the source tree safesep runs from, or ``version``
    where that is no git checkout (an installed wheel) or git is missing."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=here, capture_output=True,
                             text=True, timeout=5, check=False)
    except (OSError, subprocess.SubprocessError):
        return version
    text = out.stdout.strip()
    return text if out.returncode == 0 and text else version


def waivers(checks, mission):
    """The checks a waiver of the mission file lets pass: check, reason, owner, date."""
    acc = mission.acceptance
    out = []
    for c in checks:
        if c.get("status") != "WAIVED":
            continue
        owner = date = None
        for text_key, (owner_key, date_key) in _WAIVER_FIELDS.items():
            if getattr(acc, text_key, None) == c.get("waiver"):
                owner, date = getattr(acc, owner_key, None), getattr(acc, date_key, None)
        out.append({"check": c["identifier"], "description": c.get("description", ""), "reason": c.get("waiver"),
                    "owner": owner, "date": date})
    return out


#: The Monte Carlo runs' short names in the document control.
_RUN_SHORT = {"design_check": "Figure 4 run", "no_reduction": "Figure 5 run", "nominal": "the mission's run"}


def _sections_samples(summary):
    """Each section's samples and seed, with a short name (``short``) for the printed cover."""
    rows = [{"section": f"Monte Carlo: {r['title']}", "short": _RUN_SHORT.get(key, key), "samples": r["samples"],
             "seed": r["seed"]} for key, r in summary["runs"].items()]
    rows.append({"section": "Table 3 sweep", "short": "Table 3 sweep", "samples": summary["table3"]["samples"],
                 "seed": summary["runs"]["nominal"]["seed"]})
    for key, sec in summary.get("sections", {}).items():
        title = sec.get("title", key)
        # the added sections' own count; the envelope's and the solar scenarios' samples per scenario
        n = sec.get("section_samples", sec.get("samples"))
        if n is None:  # a section that draws no samples (the operations plan) has no row, never "None"
            continue
        rows.append({"section": title, "short": title.split(":")[0], "samples": n,
                     "seed": sec.get("seed", summary["runs"]["nominal"]["seed"])})
    return rows


def _truth_forces(mission):
    """The truth model's forces in words, from the mission's [dynamics] and [drag]."""
    dyn, drag = mission.dynamics, mission.drag
    gravity = ("a point-mass Earth" if dyn.zonal_degree == 0 else "J2" if dyn.zonal_degree == 2 else
               f"the zonal harmonics J2 to J{dyn.zonal_degree}")
    if not drag.enabled:
        air = "no drag ([drag] enabled = false)"
    elif drag.model == "nrlmsis":
        air = "drag in the NRLMSIS 2.1 density field with its day-night variation"
    elif dyn.density_model == "exponential":
        air = (f"drag in an exponential atmosphere ({dyn.rho_ref_kg_m3:g} kg/m³ at {dyn.h_ref_m / 1e3:g} km, "
               f"scale height {dyn.scale_height_m / 1e3:g} km)")
    else:
        air = f"drag at a constant density of {drag.density_kg_m3:g} kg/m³"
    rot = "co-rotating with the Earth" if dyn.rotating_atmosphere else "at rest in the inertial frame"
    return f"{gravity} and {air} on both bodies (atmosphere {rot})"


def limitations(mission, summary):
    """What this run's models left out, with its numbers (one sentence each), from what the run
    did: the model that decided the verdict and its forces, the density, the camera, the
    sample counts, and the effects no model of the run contains."""
    v = summary.get("verdict", {})
    nominal = summary["runs"]["nominal"]
    n = nominal["samples"]
    sections = summary.get("sections", {})
    truth_n = (sections.get("safety_case") or {}).get("section_samples")
    fast = fast_dynamics(mission)
    drag = mission.drag
    linear = (f"linear relative motion ({'the J2 STM of Koenig et al. 2017' if fast.j2 else 'Eq. 2, Keplerian'}, "
              "impulses by Eq. 3, differential drag by Eqs. 24–25)")
    out = []
    if v.get("model") == "nonlinear":
        out.append(f"The verdict comes from the truth model: {truth_n or n} of the {n} releases propagated numerically "
                   f"with {_truth_forces(mission)}; the Monte Carlo figures, Table 3 and the design search use "
                   f"{linear}, whose error the Fidelity section measures.")
    else:
        out.append(f"The verdict comes from {linear} (--model linear): no sample was propagated with the truth model "
                   "for it.")
    if not drag.enabled:
        out.append("Drag is switched off ([drag] enabled = false).")
    elif drag.model == "nrlmsis":
        out.append("The density is NRLMSIS 2.1 for the mission's solar and geomagnetic indices at the epoch; the "
                   "linear model takes its orbit average at the release.")
    else:
        solar = ("the solar envelope's scenarios of their own section" if "envelope" in sections or "solar" in sections
                 else "no other solar activity")
        out.append(f"Drag: one constant density for the verdict's run, {drag.density_kg_m3:g} kg/m³, for both models, "
                   f"with {solar}; no day-night variation.")
    cam = mission.camera
    out.append(f"The camera is judged along each sample's trajectory over {cam.window_start_s:g}–{cam.window_end_s:g} s "
               f"after burn 2 (range {cam.detection_range_m:g} m, half fields of view "
               f"{mission.constraints.camera_half_fov_r_deg:g}° and {mission.constraints.camera_half_fov_n_deg:g}°), "
               "as a geometric line of sight: no illumination, Earth background or detection probability.")
    out.append(f"A near-circular carrier orbit is assumed (e = {mission.carrier.eccentricity:g}; the linear model holds "
               "for e ≪ 0.01).")
    out.append(f"Maneuvers are impulsive and on time: burn 2 at the planned u2, no burn-timing error; the deployer's and "
               f"the thruster's magnitude errors (σ {mission.errors.sigma_f1:g} and {mission.errors.sigma_f2:g}) and the "
               f"attitude errors ({mission.errors.attitude_sigma_arcsec:g} arcsec per axis) are Gaussian and "
               "independent" + ("; timing and larger failures are the failure modes' section" if "failure_modes" in
                                sections else "") + ".")
    out.append("Not modelled: the orbit-determination uncertainty of the states at the release (the release is "
               "simulated from the nominal carrier state), the plume of the carrier's burn 2 on the released "
               "satellite, the deployer's tip-off rates (the released satellite's attitude and rotation), and any "
               "force on it but gravity and drag (no solar radiation pressure).")
    out.append(f"Probabilities are counts over {n} samples with 95 % Wilson intervals: an event that no sample shows "
               f"can still have a probability up to about 3/{n} = {3.0 / n:.2g}, and a threshold below that cannot be "
               "met with this many samples.")
    out.append(f"Contact is judged with spheres of the hard-body radii ([hard_body]) and the deployer's exit point "
               f"{list(mission.deployer.offset_rtn_m)} m from the carrier's centre of mass; the bodies' shapes and "
               "attitudes are not modelled.")
    return out


def document_identifier(mission, sha256):
    """The report's identifier and where it came from: ``[document] identifier`` of the mission
    file, else one derived from the mission file's SHA-256 (the same file gives the same one).

    >>> from safesep.mission.files import default_mission
    >>> document_identifier(default_mission().replace(document={"identifier": None}), "ab12" * 16)
    ('SAFESEP-AB12AB12AB12', "derived from the mission file's SHA-256 ([document] identifier not given)")
    """
    given = mission.document.identifier
    if given:
        return given, "mission file ([document] identifier)"
    return f"SAFESEP-{sha256[:12].upper()}", "derived from the mission file's SHA-256 ([document] identifier not given)"


def document_control(summary, mission, context=None, *, now=None):
    """``summary.json["document"]``: generation time (UTC), version and source revision, the
    command, the mission file and its SHA-256, the platform, each section's samples and seed,
    the waivers, the limitations and the sign-off roles."""
    ctx = context or RunContext()
    now = now or datetime.datetime.now(datetime.timezone.utc)
    sha = mission_sha256(ctx.mission_path)
    identifier, origin = document_identifier(mission, sha)
    return {
        "identifier": identifier, "identifier_origin": origin,
        "waiver_authority": list(mission.document.waiver_authority),
        "generated_at_utc": now.strftime("%Y-%m-%dT%H:%M:%SZ"),
        "safesep_version": __version__,
        "source_revision": source_revision(__version__),
        "command": ctx.command if ctx.argv else None,
        "mission_file": ctx.mission_path if ctx.mission_path is not None else f"built-in ({DEFAULT_MISSION_TOML})",
        "mission_sha256": sha,
        "platform": platform_versions(),
        "samples_and_seeds": _sections_samples(summary),
        "waivers": waivers(summary["checks"], mission),
        "limitations": limitations(mission, summary),
        "sign_off": [{"role": r, "name": None, "date": None, "signature": None} for r in SIGN_OFF_ROLES],
    }


def run_context_of(args):
    """The document control's record of the command of ``args`` (its parsed options): a :class:`RunContext`
    with the command line and the values it gave to mission fields."""
    values = {".".join(OVERRIDES[a]): getattr(args, a) for a in OVERRIDES if getattr(args, a, None) is not None}
    if getattr(args, "dynamics", None) is not None:
        values["dynamics.fast_model"] = args.dynamics
    if getattr(args, "rng", None) is not None:
        values["montecarlo.rng"] = args.rng
    if getattr(args, "no_drag", False):
        values["drag.enabled"] = False
    for key in CARRIER_FILES:
        if getattr(args, key, None) is not None:
            values[key] = getattr(args, key)
    return RunContext(argv=list(getattr(args, "argv", []) or []), mission_path=args.mission, command_line_values=values)
