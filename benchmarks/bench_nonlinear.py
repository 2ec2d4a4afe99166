"""Nonlinear propagation benchmark: dispersed BIROS/AVANTI releases, J2 + drag on each body,
deployer impulse at t = 0 and carrier burn 2 at the carrier's mean u1 + 3 pi, propagated to 33 h.

Prints, all measured in this run:
- the truth engine's candidates (:data:`CANDIDATES`, issue 31; :func:`safesep.truth.engine.run_truth`):
  each in its own process, the present engine (the code of ``--baseline-ref``, default main before the expansion,
  exported by ``git archive``) first, on the same ``--truth-samples`` releases of the Monte Carlo
  (10^5 by default) propagated to E24 (about 26.5 h after the release) with every physical field
  (mean ROE, R-N and 3-D minima and their times, camera fractions; the linear fields, which a run
  has, given and not timed): CPU time per release, its ratio to the present engine's, the 10^5
  estimate on the cores (CPU time / cores), the load average, and the accuracy contract's
  largest differences from REFERENCE (64 nodes per revolution, tol 1e-13) on the contract's
  releases (samples 0..31 and the tails of the present engine's releases, printed; the same as
  ``tests/test_truth_contract.py``'s for ``--truth-samples 20000``);
- safesep's propagator (heyoka Taylor, batch mode, 2 threads): wall time of N releases, with
  burn 2 found by event detection on the mean argument of latitude, and per release;
- the candidate it was chosen against: a numba-compiled fixed-step 8th-order Runge-Kutta
  (Dormand-Prince 8(5,3) weights from scipy's DOP853 table) across samples, both bodies with
  the same steps, at two step sizes: time per release and its error against the Taylor
  integrator (relative position, and each body's absolute position) at 33 h;
- Orekit (numerical propagator, DormandPrince853, J2OnlyPerturbation, drag, ImpulseManeuver
  in QSW) on a few of the same releases: time per release, and the ratio to safesep.

Run: ``.venv/bin/python benchmarks/bench_nonlinear.py [--truth-samples 100000] [--samples N] [--orekit 3]
[--rk-samples 2000] [--candidates 0,5] [--baseline-ref main]``. The machine is shared: CPU time per release is the comparable number; the
wall time on an idle machine is estimated from it as CPU time / cores and printed as such.
"""

import argparse
import math
import os
import sys
import time

import numpy as np

from safesep.constants import ARCSEC_RAD, J2_EARTH, MU_EARTH_M3_S2, R_EARTH_M
from safesep.mission.design import design_separation
from safesep.mission.files import default_mission
from safesep.dynamics.propagation import (carrier_initial_state, find_time_of_argument_of_latitude, force_model,
                                 propagate_release, rtn_to_inertial)

HORIZON_S = 33 * 3600.0


def dispersed_releases(design, n, seed):
    """The Monte Carlo's dispersions (f1, f2, 30 arcsec attitude per axis, dB 20 %), drawn here
    with numpy's Philox: a timing workload, not the Monte Carlo's streams."""
    gen = np.random.Generator(np.random.Philox(seed))
    f1 = gen.normal(1.0, 0.1, n)
    f2 = gen.normal(1.0, 0.05, n)
    att = gen.normal(0.0, 30 * ARCSEC_RAD, (2, 3, n))
    dv1 = np.array(design.dv1_rtn_m_s)[:, None] * f1 + np.cross(att[0], np.array(design.dv1_rtn_m_s)[:, None] * f1,
                                                               axis=0)
    p = 0.055
    dv2_rel = np.array(design.dv2_relative_rtn_m_s) - np.array([0.0, math.copysign(p, design.dv2_relative_rtn_m_s[1]),
                                                                0.0])
    burn = -dv2_rel[:, None] * f2
    dv2 = burn + np.cross(att[1], burn, axis=0)
    db = design.delta_b_m2_kg * (1.0 + 0.2 * gen.standard_normal(n))
    return dv1, dv2, db


# --- the candidate integrator: numba fixed-step RK8 across samples --------------------------------

def make_rk8():
    import numba
    from scipy.integrate._ivp import dop853_coefficients as dop

    s = dop.N_STAGES
    a_tab = np.ascontiguousarray(dop.A[:s, :s])
    b_tab = np.ascontiguousarray(dop.B)
    c_tab = np.ascontiguousarray(dop.C[:s])
    mu, re, j2 = MU_EARTH_M3_S2, R_EARTH_M, J2_EARTH

    @numba.njit(cache=False, fastmath=False)
    def accel(y, o, b, rho, out):
        x, yy, z = y[o], y[o + 1], y[o + 2]
        r2 = x * x + yy * yy + z * z
        r = math.sqrt(r2)
        k = -mu / (r2 * r)
        f = 1.5 * j2 * mu * re * re / (r2 * r2 * r)
        zz = 5.0 * z * z / r2
        vx, vy, vz = y[o + 3], y[o + 4], y[o + 5]
        d = -0.5 * rho * b * math.sqrt(vx * vx + vy * vy + vz * vz)
        out[o] = vx
        out[o + 1] = vy
        out[o + 2] = vz
        out[o + 3] = k * x + f * x * (zz - 1.0) + d * vx
        out[o + 4] = k * yy + f * yy * (zz - 1.0) + d * vy
        out[o + 5] = k * z + f * z * (zz - 3.0) + d * vz

    @numba.njit(cache=False)
    def advance(y, t0, t1, h_max, b_c, b_d, rho):
        n_steps = max(1, int(math.ceil((t1 - t0) / h_max)))
        h = (t1 - t0) / n_steps
        k = np.empty((s, 12))
        tmp = np.empty(12)
        for _ in range(n_steps):
            for i in range(s):
                for m in range(12):
                    acc = y[m]
                    for j in range(i):
                        acc += h * a_tab[i, j] * k[j, m]
                    tmp[m] = acc
                accel(tmp, 0, b_c, rho, k[i])
                accel(tmp, 6, b_d, rho, k[i])
            for m in range(12):
                acc = 0.0
                for i in range(s):
                    acc += b_tab[i] * k[i, m]
                y[m] += h * acc

    @numba.njit(parallel=True, cache=False)
    def run(y0, t2, dv2_rtn, t_end, h_max, b_c, b_d, rho):
        n = y0.shape[0]
        out = np.empty((n, 12))
        for q in numba.prange(n):
            y = y0[q].copy()
            advance(y, 0.0, t2[q], h_max, b_c, b_d[q], rho)
            # carrier burn in its RTN frame
            rx, ry, rz, vx, vy, vz = y[0], y[1], y[2], y[3], y[4], y[5]
            rn = math.sqrt(rx * rx + ry * ry + rz * rz)
            er = (rx / rn, ry / rn, rz / rn)
            hx, hy, hz = ry * vz - rz * vy, rz * vx - rx * vz, rx * vy - ry * vx
            hn = math.sqrt(hx * hx + hy * hy + hz * hz)
            en = (hx / hn, hy / hn, hz / hn)
            et = (en[1] * er[2] - en[2] * er[1], en[2] * er[0] - en[0] * er[2], en[0] * er[1] - en[1] * er[0])
            for m in range(3):
                y[3 + m] += dv2_rtn[q, 0] * er[m] + dv2_rtn[q, 1] * et[m] + dv2_rtn[q, 2] * en[m]
            advance(y, t2[q], t_end, h_max, b_c, b_d[q], rho)
            out[q] = y
        return out

    return run


# --- Orekit: one release = two numerical propagations ------------------------------------------------

def orekit_release(r0, v0, dv1_rtn, t2, dv2_rtn, b_c, b_d, rho):
    """Both bodies with Orekit over the horizon; returns the two final positions (3,) [m]."""
    from org.hipparchus.geometry.euclidean.threed import Vector3D
    from org.hipparchus.ode.nonstiff import DormandPrince853Integrator
    from org.orekit.attitudes import LofOffset
    from org.orekit.bodies import OneAxisEllipsoid
    from org.orekit.forces.drag import DragForce, IsotropicDrag
    from org.orekit.forces.gravity import J2OnlyPerturbation
    from org.orekit.forces.maneuvers import ImpulseManeuver
    from org.orekit.frames import FramesFactory, LOFType
    from org.orekit.models.earth.atmosphere import SimpleExponentialAtmosphere
    from org.orekit.orbits import CartesianOrbit, OrbitType
    from org.orekit.propagation import SpacecraftState
    from org.orekit.propagation.events import DateDetector
    from org.orekit.propagation.numerical import NumericalPropagator
    from org.orekit.time import AbsoluteDate, TimeScalesFactory
    from org.orekit.utils import PVCoordinates

    frame = FramesFactory.getGCRF()
    epoch = AbsoluteDate(2026, 1, 1, 0, 0, 0.0, TimeScalesFactory.getTAI())
    earth = OneAxisEllipsoid(R_EARTH_M, 0.0, frame)  # spherical, inertial: atmosphere at rest
    atmosphere = SimpleExponentialAtmosphere(earth, rho, 515e3, 1e30)  # constant density
    finals = []
    v_dep = v0 + rtn_to_inertial(dv1_rtn, r0, v0)
    for v, b, burn in ((v0, b_c, True), (v_dep, b_d, False)):
        orbit = CartesianOrbit(PVCoordinates(Vector3D(*map(float, r0)), Vector3D(*map(float, v))), frame, epoch,
                               MU_EARTH_M3_S2)
        integrator = DormandPrince853Integrator(1e-3, 300.0, 1e-4, 1e-13)
        prop = NumericalPropagator(integrator)
        prop.setOrbitType(OrbitType.CARTESIAN)
        prop.setInitialState(SpacecraftState(orbit, 1.0))
        prop.addForceModel(J2OnlyPerturbation(MU_EARTH_M3_S2, R_EARTH_M, J2_EARTH, frame))
        prop.addForceModel(DragForce(atmosphere, IsotropicDrag(float(b), 1.0)))
        if burn:
            prop.addEventDetector(ImpulseManeuver(DateDetector(epoch.shiftedBy(float(t2))), LofOffset(frame, LOFType.QSW),
                                                  Vector3D(*map(float, dv2_rtn)), 1e30))
        state = prop.propagate(epoch.shiftedBy(HORIZON_S))
        p = state.getPVCoordinates(frame).getPosition()
        finals.append(np.array([p.getX(), p.getY(), p.getZ()]))
    return finals


#: The truth engine's candidates (issue 31), each run in its own process on the same releases:
#: name -> (code, gradient, nodes per revolution, tolerance, lanes). "main" is the present engine
#: (the code of git ref ``--baseline-ref``, exported by ``git archive``); "branch" this checkout.
#: gradient: "written" (forces.zonal_acceleration) or "potential" (heyoka's derivative of the
#: potential, main's right-hand side).
CANDIDATES = {
    "present engine (main: 32 nodes, 1e-8, 8 lanes)": ("main", "potential", 32, 1e-8, 8),
    "present engine (--baseline-ref: SAFETY_CASE, every release propagated)": ("main", "written", 32, 1e-8, 32),
    "this branch, main's right-hand side (copies saved)": ("branch", "potential", 32, 1e-8, 8),
    "written J2 gradient (c), 32 nodes, 1e-8, 8 lanes": ("branch", "written", 32, 1e-8, 8),
    "written, 4 lanes (a)": ("branch", "written", 32, 1e-8, 4),
    "written, 16 lanes": ("branch", "written", 32, 1e-8, 16),
    "written, 32 lanes: SAFETY_CASE": ("branch", "written", 32, 1e-8, 32),
    "written, 64 lanes": ("branch", "written", 32, 1e-8, 64),
    "written, tol 1e-7 (a)": ("branch", "written", 32, 1e-7, 8),
    "written, 24 nodes (b)": ("branch", "written", 24, 1e-8, 8),
    "written, 28 nodes, 32 lanes (b)": ("branch", "written", 28, 1e-8, 32),
    "propagated in full (32 lanes, no expansion)": ("branch", "written", 32, 1e-8, 32, 0),
    "cubic expansion, 32 nodes, 1e-8: SAFETY_CASE": ("branch", "written", 32, 1e-8, 32, 3),
}

#: The present engine's code: main before the expansion (issue 31).
BASELINE_REF = "3fc686b"

#: The candidates run by default (``--candidates`` names others by index): the present engine
#: first, then this branch without and with the expansion (issue 31).
DEFAULT_CANDIDATES = ("present engine (--baseline-ref: SAFETY_CASE, every release propagated)", "propagated in full (32 lanes, no expansion)",
                      "cubic expansion, 32 nodes, 1e-8: SAFETY_CASE")

#: The fields whose tails the contract's releases hold (the contract itself is the engine's,
#: :data:`safesep.truth.releases.CONTRACT`, read in the parent: a candidate's child may run code
#: that predates it).
DISTANCE_FIELDS = ("ada_e2_m", "adlambda_e24_m", "ade_e2_m", "adi_e2_m", "rn_min_m", "d3_min_m", "rn_min_after_burn2_m",
                   "d3_min_before_burn2_m", "rn_min_before_burn2_m")
FRACTION_FIELDS = ("cam_fov_out_frac", "cam_range_out_frac", "cam_out_frac")


def candidate_child(spec, n, workers, out_path):
    """One candidate in this process (``--candidate``): warm-up, then the truth engine on n
    releases of the mission's seed; saves every physical field and the timing to ``out_path``."""
    code, gradient, nodes, tol, lanes = spec[:5]
    import safesep
    if code == "branch":
        import functools
        from safesep.dynamics import forces, integrators
        integrators.heyoka_equations = functools.partial(forces.heyoka_equations, gradient=gradient)
    from safesep.truth import engine as truth
    from safesep.truth.fields import PHYSICAL_FIELDS, linear_physical_fields
    from safesep.truth.nonlinear import NonlinearModel, TruthSettings
    mission = default_mission()
    settings = TruthSettings(nodes_per_rev=nodes, tol=tol, lanes=lanes)
    if len(spec) > 5:  # the expansion's degree (issue 31), where the code has it
        settings = TruthSettings(nodes_per_rev=nodes, tol=tol, lanes=lanes, expansion=spec[5])
    nm = NonlinearModel.from_mission(mission, "j2+drag")
    seed = mission.montecarlo.seed
    linear = linear_physical_fields(mission, samples=n, seed=seed, workers=workers)  # not timed, as a run has them
    truth.run_truth(mission, samples=16, seed=seed, model=nm, settings=settings, workers=workers)  # compiles
    load0 = os.getloadavg()[0]
    res = truth.run_truth(mission, samples=n, seed=seed, model=nm, settings=settings, workers=workers,
                          linear_fields=linear)
    np.savez(out_path, cpu_s=res.timing["cpu_s"], wall_s=res.timing["wall_s"], load0=load0,
             load1=os.getloadavg()[0], source=os.path.dirname(safesep.__file__),
             **{k: res.fields[k] for k in PHYSICAL_FIELDS})


def _baseline_source(ref, tmp):
    """The code of git ``ref`` (``git archive``) in ``tmp``, with this checkout's ahead-of-time
    extension (the compiled kernels the truth engine does not change): its ``src`` directory."""
    import glob
    import shutil
    import subprocess
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    os.makedirs(tmp, exist_ok=True)
    archive = subprocess.run(["git", "-C", root, "archive", ref], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
    for so in glob.glob(os.path.join(root, "src", "safesep", "_aot*.so")):
        shutil.copy(so, os.path.join(tmp, "src", "safesep"))
    return os.path.join(tmp, "src")


def contract_samples(fields, first=32):
    """The accuracy contract's releases: samples 0..first-1 and the tails, the samples with the
    smallest and the largest value of every distance field (nearest each limit) and the largest
    camera fractions, of the n releases (sorted indices)."""
    idx = set(range(first))
    for k in DISTANCE_FIELDS:
        x = np.asarray(fields[k], dtype=float)
        if np.any(np.isfinite(x)):
            idx |= {int(np.nanargmin(x)), int(np.nanargmax(x))}
    for k in FRACTION_FIELDS:
        x = np.asarray(fields[k], dtype=float)
        if np.any(np.isfinite(x)):
            idx.add(int(np.nanargmax(x)))
    return np.array(sorted(idx))


def contract_differences(fields, reference, window_s):
    """Largest |field - reference| on the contract's releases: metres (distances), seconds (times
    and the fractions times the camera window) and the field of each, by the engine's own
    comparison (:func:`safesep.truth.expansion.contract_check`; NaN in both counts as equal, in
    one only as a broken contract)."""
    from safesep.truth.expansion import contract_check

    d = contract_check(fields, reference, window_s)
    return {unit: (d[kind], d[kind + "_field"] or "-")
            for unit, kind in (("m", "distance_m"), ("s", "time_s"), ("frac_s", "fraction_s"))}


def truth_section(mission, n, workers, baseline_ref=None, candidates=None):
    """The truth engine's candidates on n releases each (every one in its own process, the present
    engine among them): CPU time per release, the 10^5 estimate on the cores, and the accuracy
    contract's largest differences from REFERENCE on the contract's releases."""
    import json
    import subprocess
    import tempfile
    from safesep.truth import engine as truth
    from safesep.truth.fields import PHYSICAL_FIELDS, camera_setup
    from safesep.truth.nonlinear import REFERENCE, SAFETY_CASE, NonlinearModel
    from safesep.truth.releases import CONTRACT

    contract_m, contract_s = CONTRACT["distance_m"], CONTRACT["time_s"]

    cores = os.cpu_count()
    names = list(DEFAULT_CANDIDATES) if candidates is None else candidates
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        main_src = _baseline_source(baseline_ref or BASELINE_REF, os.path.join(tmp, "main")) if any(
            CANDIDATES[k][0] == "main" for k in names) else None
        for name in names:
            spec = CANDIDATES[name]
            env = dict(os.environ)
            if spec[0] == "main":
                env["PYTHONPATH"] = main_src
            out = os.path.join(tmp, f"{len(runs)}.npz")
            subprocess.run([sys.executable, os.path.abspath(__file__), "--candidate", json.dumps(spec),
                            "--candidate-out", out, "--truth-samples", str(n), "--threads", str(workers)],
                           check=True, env=env)
            with np.load(out) as z:
                runs[name] = {k: z[k] for k in z.files}
            print(f"  ran {name} ({runs[name]['source']}): {float(runs[name]['cpu_s']) / n * 1e3:.3f} ms CPU per "
                  f"release", flush=True)
    present = runs[names[0]]
    idx = contract_samples(present)
    nm = NonlinearModel.from_mission(mission, "j2+drag")
    cam = camera_setup(mission)
    seed = mission.montecarlo.seed
    ref = truth.truth_fields_of_samples(nm, cam, seed, idx, nm.p_m_s, settings=REFERENCE)
    window = cam.window_s[1] - cam.window_s[0]
    print(f"truth engine candidates: {n} releases each to E24, J2 + drag on both bodies, every physical field, "
          f"{workers} threads, {cores} cores (timed in the same run, each in its own process); accuracy contract: "
          f"every physical field within {contract_m * 100:g} cm and {contract_s:g} s of REFERENCE "
          f"({REFERENCE.nodes_per_rev} nodes/rev, tol {REFERENCE.tol:g}) on {idx.size} releases (samples 0..31 "
          f"and the tails of the present engine's {n}: {idx.tolist()})")
    print(f"  {'candidate':<52} {'ms CPU/release':>14} {'vs present':>10} {'10^5 on ' + str(cores) + ' cores':>16} "
          f"{'load':>9}  largest |difference| from REFERENCE (m; s; fractions x window s)")
    base = float(present["cpu_s"]) / n
    for name in names:
        r = runs[name]
        per = float(r["cpu_s"]) / n
        diff = contract_differences({k: r[k][idx] for k in PHYSICAL_FIELDS}, ref, window)
        ok = diff["m"][0] <= contract_m and diff["s"][0] <= contract_s and diff["frac_s"][0] <= contract_s
        print(f"  {name:<52} {per * 1e3:>14.3f} {base / per:>9.2f}x {per * 1e5 / cores:>14.1f} s "
              f"{float(r['load0']):>4.1f}-{float(r['load1']):<4.1f} {diff['m'][0]:.2g} m ({diff['m'][1]}); "
              f"{diff['s'][0]:.2g} s ({diff['s'][1]}); {diff['frac_s'][0]:.2g} s ({diff['frac_s'][1]}) "
              f"{'within' if ok else 'OUTSIDE'} the contract")
    print(f"  the safety case's settings: {SAFETY_CASE}")
    return base


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--truth-samples", type=int, default=100_000, help="releases of the truth engine (0: skip)")
    parser.add_argument("--samples", type=int, default=10_000, help="releases of the propagator comparison")
    parser.add_argument("--rk-samples", type=int, default=2000)
    parser.add_argument("--orekit", type=int, default=3, help="releases propagated by Orekit")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=2015)
    parser.add_argument("--baseline-ref", default=BASELINE_REF, help="git ref of the present truth engine")
    parser.add_argument("--candidates", default=None, help="comma-separated indices into CANDIDATES (default DEFAULT_CANDIDATES)")
    parser.add_argument("--candidate", default=None, help=argparse.SUPPRESS)  # a child: one candidate
    parser.add_argument("--candidate-out", default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.candidate is not None:
        import json
        candidate_child(tuple(json.loads(args.candidate)), args.truth_samples, args.threads, args.candidate_out)
        return

    mission = default_mission()
    design = design_separation(mission)
    forces = force_model(mission)
    r0, v0 = carrier_initial_state(mission, forces)
    n = args.samples
    dv1, dv2, db = dispersed_releases(design, n, args.seed)
    b_c = forces.b_carrier_m2_kg
    b_d = b_c + db
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}; threads {args.threads}")
    chosen = None if args.candidates is None else [list(CANDIDATES)[int(i)] for i in args.candidates.split(",")]
    truth_cpu = (truth_section(mission, args.truth_samples, args.threads, args.baseline_ref, chosen)
                 if args.truth_samples > 0 else None)

    # Warm-up (JIT of the Taylor integrators), not timed.
    propagate_release(r0, v0, dv1[:, :8], None, dv2[:, :8], np.array([HORIZON_S]), forces, du2_rad=3 * np.pi,
                      b_deployed_m2_kg=b_d[:8], threads=args.threads)

    t = time.perf_counter()
    cpu = time.process_time()
    t2, st2 = find_time_of_argument_of_latitude(r0[:, None], v0[:, None], np.full(n, 3 * np.pi), forces,
                                                threads=args.threads)
    t_event = time.perf_counter() - t
    t_out = np.stack([t2, t2 + 86400.0, np.full(n, HORIZON_S)], axis=-1)
    t = time.perf_counter()
    res = propagate_release(r0[:, None], v0[:, None], dv1, t2, dv2, t_out, forces, b_deployed_m2_kg=b_d,
                            threads=args.threads)
    t_prop = time.perf_counter() - t
    cpu = time.process_time() - cpu
    wall = t_event + t_prop
    per_release = wall / n
    per_release_cpu = cpu / n
    ok = int(np.sum(res.status == 0))
    print(f"safesep (heyoka Taylor, batch 8, tol 1e-13): {n} releases, 33 h, J2 + drag, both impulses, "
          f"burn 2 at mean u1 + 3 pi: {wall:.1f} s wall ({t_event:.1f} s event search + {t_prop:.1f} s "
          f"propagation), {per_release * 1e3:.3f} ms per release ({per_release_cpu * 1e3:.3f} ms CPU), {ok} ok"
          + ("" if n >= 100_000 else f"; 10^5 releases -> {per_release * 1e5:.0f} s at this rate"))
    if truth_cpu is not None:
        print(f"  truth engine / this propagation (both CPU per release, same run): {truth_cpu / per_release_cpu:.2f}")

    # The candidate: numba RK8 fixed step, both bodies with the same steps, same releases.
    m = min(args.rk_samples, n)
    run = make_rk8()
    y0 = np.empty((m, 12))
    y0[:, 0:3] = r0
    y0[:, 3:6] = v0
    y0[:, 6:9] = r0
    y0[:, 9:12] = (v0[:, None] + rtn_to_inertial(dv1[:, :m], r0[:, None], v0[:, None])).T
    dv2_rows = np.ascontiguousarray(dv2[:, :m].T)
    run(y0[:2].copy(), t2[:2].copy(), dv2_rows[:2], HORIZON_S, 60.0, b_c, b_d[:2].copy(), forces.rho_ref_kg_m3)
    ref_c = res.r_carrier_m[:, :m, 2].T
    ref_d = res.r_deployed_m[:, :m, 2].T
    import numba

    numba.set_num_threads(max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS)))
    for h in (240.0, 180.0, 120.0, 60.0):
        t = time.perf_counter()
        cpu = time.process_time()
        out = run(y0.copy(), t2[:m].copy(), dv2_rows, HORIZON_S, h, b_c, b_d[:m].copy(), forces.rho_ref_kg_m3)
        dt = (time.perf_counter() - t) / m
        dt_cpu = (time.process_time() - cpu) / m
        err_abs = max(np.max(np.linalg.norm(out[:, 0:3] - ref_c, axis=1)),
                      np.max(np.linalg.norm(out[:, 6:9] - ref_d, axis=1)))
        err_rel = np.max(np.linalg.norm((out[:, 6:9] - out[:, 0:3]) - (ref_d - ref_c), axis=1))
        print(f"candidate numba RK8 fixed step h = {h:.0f} s: {dt * 1e3:.3f} ms per release "
              f"({dt_cpu * 1e3:.3f} ms CPU; {dt_cpu / per_release_cpu:.2f}x safesep's CPU), vs Taylor at 33 h: "
              f"absolute {err_abs:.3g} m, "
              f"relative {err_rel:.3g} m (burn 2 at the same t2)")

    # safesep at a looser tolerance on the same subset: the equal-accuracy comparison.
    for tol in (1e-10,):
        propagate_release(r0, v0, dv1[:, :4], t2[:4], dv2[:, :4], t_out[:4], forces, b_deployed_m2_kg=b_d[:4],
                          threads=args.threads, tol=tol)
        t = time.perf_counter()
        cpu = time.process_time()
        loose = propagate_release(r0[:, None], v0[:, None], dv1[:, :m], t2[:m], dv2[:, :m], t_out[:m], forces,
                                  b_deployed_m2_kg=b_d[:m], threads=args.threads, tol=tol)
        dt = (time.perf_counter() - t) / m
        dt_cpu = (time.process_time() - cpu) / m
        lc, ld = loose.r_carrier_m[:, :, 2].T, loose.r_deployed_m[:, :, 2].T
        err_abs = max(np.max(np.linalg.norm(lc - ref_c, axis=1)), np.max(np.linalg.norm(ld - ref_d, axis=1)))
        err_rel = np.max(np.linalg.norm((ld - lc) - (ref_d - ref_c), axis=1))
        print(f"safesep at tol {tol:g} (propagation only): {dt * 1e3:.3f} ms per release ({dt_cpu * 1e3:.3f} ms CPU), "
              f"vs tol 1e-13 at 33 h: absolute {err_abs:.3g} m, relative {err_rel:.3g} m")

    # Orekit on a few of the same releases.
    if args.orekit > 0:
        sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
        from orekit_env import orekit

        orekit()
        orekit_release(r0, v0, dv1[:, 0], t2[0], dv2[:, 0], b_c, b_d[0], forces.rho_ref_kg_m3)  # JVM warm-up
        from safesep.truth.engine import DEFAULT_TOL

        t = time.perf_counter()
        finals = [orekit_release(r0, v0, dv1[:, j], t2[j], dv2[:, j], b_c, b_d[j], forces.rho_ref_kg_m3)
                  for j in range(args.orekit)]
        per_orekit = (time.perf_counter() - t) / args.orekit
        k = args.orekit
        at_truth_tol = propagate_release(r0[:, None], v0[:, None], dv1[:, :k], t2[:k], dv2[:, :k], t_out[:k], forces,
                                         b_deployed_m2_kg=b_d[:k], threads=args.threads, tol=DEFAULT_TOL)
        print(f"Orekit 13 (DormandPrince853, 1e-4 m / 1e-13): {per_orekit * 1e3:.1f} ms per release "
              f"({args.orekit} releases); safesep's propagation at tol 1e-13 is {per_orekit / per_release:.0f}x faster")
        for label, run in (("tol 1e-13", res), (f"the truth engine's tol {DEFAULT_TOL:g}", at_truth_tol)):
            diffs = [(np.linalg.norm(pc - run.r_carrier_m[:, j, 2]),
                      np.linalg.norm((pd - pc) - (run.r_deployed_m[:, j, 2] - run.r_carrier_m[:, j, 2])))
                     for j, (pc, pd) in enumerate(finals)]
            worst = np.max(np.array(diffs), axis=0)
            print(f"  safesep at {label} vs Orekit, difference at 33 h: carrier {worst[0]:.3g} m, "
                  f"relative {worst[1]:.3g} m")


if __name__ == "__main__":
    main()
