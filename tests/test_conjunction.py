"""Conjunction-grade collision probability (issue 32) against NASA CARA's published test cases.

Every expected value comes from github.com/nasa/CARA_Analysis_Tools at commit
a80d01639ad80b55ae4dddd9429fcc0d471e1c26 (June 2026), file named at each value; the CDMs are
that commit's ``DataFiles/SampleCDMs/`` files, copied with their NASA Open Source Agreements
into ``tests/data/cara/`` (see its README). No CARA code is used or copied.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import safesep.api as api
from safesep.conjunction.pc2d import max_pc_over_scale, pc_against_scale
from safesep.conjunction.validity import validity_2d
from safesep.dynamics.window import propagate_window
from safesep.conjunction.importance import draw, weights
from safesep.conjunction.sdmc import _proposal, covariance_sqrt

DATA = Path(__file__).parent / "data" / "cara"

#: DistributedMatlab/ProbabilityOfCollision/Pc3D_Hall_Utils/Output_AlfanoTestCases_Pc3D/
#: A09TestCases_01_12_Distributed.csv: case -> (HBR [m], CARA_Pc2D, CARA_Pc3D, CARA_PcMC (1e8 samples)).
ALFANO = {
    1: (15.0, 0.146749500506248, 0.216808362760001, 0.21686537),
    2: (4.0, 0.00622226705532899, 0.0155677489682704, 0.0155469),
    3: (15.0, 0.100351017066071, 0.100336423200142, 0.10034086),
    4: (15.0, 0.0493220745447709, 0.0736404193831196, 0.07364054),
    5: (10.0, 0.044492344523551, 0.0444898133497832, 0.04446611),
    6: (10.0, 0.00433545396136356, 0.00433313097018186, 0.00432422),
    7: (10.0, 0.000158146485930144, 0.000161841230198079, 0.00016011),
    8: (4.0, 0.036947965085717, 0.0352501749613797, 0.03523735),
    9: (6.0, 0.290161522245745, 0.279834261489978, 0.27977477),
    10: (6.0, 0.290161522245745, 0.364063796450824, 0.36404591),
    11: (4.0, 0.00267203364642589, 0.00244074884499185, 0.00243642),
}
#: The windows TCA +- TLimit [s]: DistributedMatlab/ProbabilityOfCollision/UnitTests/Pc3D_Hall_UnitTest.m, AlfanoTLimit.
TLIMIT = {1: 21600, 2: 21600, 3: 21600, 4: 21600, 5: 1419, 6: 1419, 7: 1419, 8: 10135, 9: 10800, 10: 21600, 11: 1420}
#: The slow encounters, where the 2-D method fails (issue 32; Alfano 2009 classes them nonlinear).
SLOW = (1, 2, 4, 9, 10)

half_a_percent = 0.005
one_permille = 1e-3
a_part_per_billion = 1e-9
#: Monte Carlo samples per case: importance sampling makes 2000 enough for a 2-4 % interval.
MC_SAMPLES = 2000
MC_SEED = 2015


@pytest.fixture(scope="session")
def alfano():
    """case -> (CDM, r1, v1, C1, r2, v2, C2): inertial states and covariances at TCA."""
    out = {}
    for case in ALFANO:
        cdm = api.read_cdm(DATA / f"AlfanoTestCase{case:02d}.cdm")
        o1, o2 = cdm.objects
        out[case] = (cdm, o1.r_m, o1.v_m_s, api.covariance_to_inertial(o1.cov_rtn, o1.r_m, o1.v_m_s),
                     o2.r_m, o2.v_m_s, api.covariance_to_inertial(o2.cov_rtn, o2.r_m, o2.v_m_s))
    return out


def two_body():
    return api.ForceModel(zonal_degree=0)


@pytest.mark.parametrize("case", sorted(ALFANO))
def test_the_cdms_give_cara_hard_body_radius(alfano, case):
    """``COMMENT HBR`` of each CDM is the HBR of A09TestCases_01_12_Distributed.csv."""
    assert alfano[case][0].hbr_m == ALFANO[case][0]


@pytest.mark.parametrize("case", sorted(ALFANO))
def test_2d_pc_within_half_a_percent_of_cara_pc2d(alfano, case):
    cdm, *states = alfano[case]
    pc = float(api.pc2d(*states, cdm.hbr_m))
    assert abs(pc / ALFANO[case][1] - 1.0) < half_a_percent


@pytest.mark.parametrize("case", SLOW + (3, 7))
def test_3d_nc_within_half_a_percent_of_cara_pc3d(alfano, case):
    """Hall's 3-D Nc (CARA_Pc3D, windows of Pc3D_Hall_UnitTest.m); here with Cartesian linear
    covariances. The slow cases, a fast one (3) and the smallest Pc (7) keep the file fast; all
    eleven agree to 0.25 %."""
    cdm, *states = alfano[case]
    n = api.nc3d(*states, cdm.hbr_m, (-TLIMIT[case], TLIMIT[case]), two_body())
    assert abs(n.nc / ALFANO[case][2] - 1.0) < half_a_percent


@pytest.mark.parametrize("case", sorted(ALFANO))
def test_the_2d_method_is_flagged_invalid_on_the_slow_encounters_and_valid_on_the_linear_ones(alfano, case):
    cdm, *states = alfano[case]
    enc = api.encounter(*states, cdm.hbr_m)
    v = validity_2d(enc, *states, cdm.hbr_m, (-TLIMIT[case], TLIMIT[case]), two_body())
    if case in SLOW:
        assert not v.valid and v.reasons
    if case in (3, 5):  # Alfano (2009) classes 3 and 5 as linear relative motion
        assert v.valid and v.variation < 0.01


@pytest.mark.parametrize("case", SLOW)
def test_monte_carlo_holds_cara_pcmc_in_its_95_percent_interval(alfano, case):
    cdm, *states = alfano[case]
    mc = api.pc_monte_carlo(*states, cdm.hbr_m, TLIMIT[case], samples=MC_SAMPLES, seed=MC_SEED, importance=True)
    assert mc.samples == MC_SAMPLES and mc.failed == 0 and mc.importance
    assert mc.ci95[0] <= ALFANO[case][3] <= mc.ci95[1]
    assert mc.relative_error < 0.05                  # a meaningful interval, not [0, 1]
    if case != 9:  # and it tells the 2-D Pc wrong (case 9: 2-D 3.6 % high, within reach of 2000 samples)
        assert not mc.ci95[0] <= ALFANO[case][1] <= mc.ci95[1]


def test_the_window_edge_decides_cases_9_and_10(alfano):
    """One conjunction, two windows (10800 s and 21600 s): pairs already in contact at the start of
    the shorter window collided before it (Hall et al. 2018, Eq. 7), so its Pc is lower."""
    cdm, *states = alfano[9]
    short = api.pc_monte_carlo(*states, cdm.hbr_m, 10800, samples=1000, seed=1, importance=False)
    long = api.pc_monte_carlo(*states, cdm.hbr_m, 21600, samples=1000, seed=1, importance=False)
    assert short.hits < long.hits
    assert short.ci95[0] <= ALFANO[9][3] <= short.ci95[1] and long.ci95[0] <= ALFANO[10][3] <= long.ci95[1]


def test_importance_weights_average_to_one(alfano):
    """Under the proposal, E[phi / q] = 1: the weights are the densities' ratio (case 2, 10^5 draws)."""
    cdm, r1, v1, c1, r2, v2, c2 = alfano[2]
    prop = _proposal(r1, v1, c1, r2, v2, c2, covariance_sqrt(c1), covariance_sqrt(c2), cdm.hbr_m, -21600.0, 21600.0,
                     two_body(), 0.25)
    w = weights(prop, draw(np.random.default_rng(7), prop, 100_000))
    assert abs(w.mean() - 1.0) < 5.0 * w.std() / math.sqrt(w.size)
    assert w.max() <= 4.0 + 1e-12


def test_same_seed_same_numbers_whatever_the_threads(alfano):
    cdm, *states = alfano[5]
    a = api.pc_monte_carlo(*states, cdm.hbr_m, 1419, samples=300, seed=3, threads=1)
    b = api.pc_monte_carlo(*states, cdm.hbr_m, 1419, samples=300, seed=3, threads=2)
    assert (a.estimate, a.hits, a.ci95) == (b.estimate, b.hits, b.ci95)


# --- The Omitron cases (PcCircle_UnitTest.m, Pc2D_Foster_UnitTest.m) -------------------------------------

OMITRON_1 = dict(r1=[378.39559, 4305.721887, 5752.767554], v1=[2.360800244, 5.580331936, -4.322349039],
                 r2=[374.5180598, 4307.560983, 5751.130418], v2=[-5.388125081, -3.946827739, 3.322820358],
                 c1=[[44.5757544811362, 81.6751751052616, -67.8687662707124],
                     [81.6751751052616, 158.453402956163, -128.616921644857],
                     [-67.8687662707124, -128.616921644858, 105.490542562701]],
                 c2=[[2.31067077720423, 1.69905293875632, -1.4170164577661],
                     [1.69905293875632, 1.24957388457206, -1.04174164279599],
                     [-1.4170164577661, -1.04174164279599, 0.869260558223714]], hbr=0.020)


def _pc(case, scale=1.0):
    """2-D Pc of a case given in km (scale 1e3: the same in metres)."""
    a = {k: np.asarray(v, dtype=float) for k, v in case.items()}
    return float(api.pc2d(a["r1"] * scale, a["v1"] * scale, a["c1"] * scale ** 2, a["r2"] * scale, a["v2"] * scale,
                          a["c2"] * scale ** 2, a["hbr"] * scale))


def test_omitron_case_1():
    """PcCircle_UnitTest.m testOmitronCase1a (2.706023476569787e-05, PcCircle's integral) and
    Pc2D_Foster_UnitTest.m testCircularHBR (2.70601573490125e-05 at its 1e-9 tolerance, 0.1 %),
    in km as given and in metres."""
    for scale in (1.0, 1e3):
        pc = _pc(OMITRON_1, scale)
        assert abs(pc / 2.706023476569787e-05 - 1.0) < 1e-7
        assert abs(pc / 2.70601573490125e-05 - 1.0) < one_permille


def test_omitron_case_2():
    """PcCircle_UnitTest.m testOmitronCase2: 1.807363058494765e-01 (to 0.05 %: CARA's PcCircle and
    Foster's integral over the same projected covariance differ at 1e-4 where the covariance is
    far from round; brute-force quadrature agrees with safesep's to 1e-12)."""
    case = dict(r1=[-3239.128337196251, 2404.575152356222, 5703.228541709001],
                v1=[-3.745768373154199, 5.012339015927846, -4.231864565717194],
                r2=[-3239.138264917246, 2404.568320465936, 5703.235605231182],
                v2=[6.110192790100711, -1.767321407894830, 4.140369261741708],
                c1=(np.array([[0.342072996423899, -0.412677096778269, 0.371500417511149],
                              [-0.412677096778269, 0.609905946319294, -0.540401385544286],
                              [0.371500417511149, -0.540401385544286, 0.521238634755377]]) * 1e-3).tolist(),
                c2=[[0.028351300975134, -0.008204103437377, 0.019253747960155],
                    [-0.008204103437377, 0.002404377774847, -0.005586512197914],
                    [0.019253747960155, -0.005586512197914, 0.013289250260317]], hbr=0.020)
    assert abs(_pc(case) / 1.807363058494765e-01 - 1.0) < 5e-4


def test_omitron_hard_body_radii_from_zero_to_infinity():
    """PcCircle_UnitTest.m testMultipleElements: one conjunction, eight radii, in one call (metres)."""
    r1 = np.array([-6.227006552549310e+06, -3.000839638747010e+06, -1.932569099062626e+05])
    v1 = np.array([2.983983865443772e+03, -5.973188938878403e+03, -3.622262843716804e+03])
    c1 = np.array([[2.329248149898317e+04, -4.624097512511387e+04, -2.810352472705708e+04],
                   [-4.624097512511387e+04, 9.189373058443272e+04, 5.583858286675660e+04],
                   [-2.810352472705708e+04, 5.583858286675660e+04, 3.396506000245927e+04]])
    r2 = np.array([-6.231009268962734e+06, -2.993196148130401e+06, -1.761401651747054e+05])
    v2 = np.array([-3.255968208692156e+02, 9.946514541875586e+02, -7.507340539210305e+03])
    c2 = np.array([[3.689149893147051e+07, -1.200669748208798e+08, 9.002535247181211e+08],
                   [-1.200669748208798e+08, 3.907735722225543e+08, -2.929990982074453e+09],
                   [9.002535247181211e+08, -2.929990982074453e+09, 2.196888928197153e+10]])
    hbr = np.array([0.0, 1e1, 1e2, 1e3, 3e3, 1e4, 3e4, np.inf])
    expected = np.array([0.0, 2.514939701718358e-15, 1.232312816404174e-05, 6.343318773183237e-03,
                         1.917884657463699e-02, 6.389821634646267e-02, 1.900663422510684e-01, 1.0])
    pc = api.pc2d(r1[:, None], v1[:, None], c1[:, :, None], r2[:, None], v2[:, None], c2[:, :, None], hbr)
    assert pc[0] == 0.0 and pc[-1] == 1.0
    np.testing.assert_allclose(pc[1:-1], expected[1:-1], rtol=5e-4)


@pytest.mark.parametrize("case, expected", [(1, 4.24233551288858e-07), (2, 4.2421193442297e-07),
                                            (4, 1.56178901385447e-06), (6, 1.27770802292292e-08)])
def test_omitron_zero_miss_cases(alfano, case, expected):
    """PcCircle_UnitTest.m testZeroMissRelVelSingly: Alfano CDMs with r2 = r1 (cases 2 and 4, a
    zero miss) and HBR 0.010 km; that test passes positions in km with the covariance numbers of
    m^2, i.e. the covariance x 1e6 in SI units, as here."""
    cdm, r1, v1, c1, r2, v2, c2 = alfano[case]
    pc = float(api.pc2d(r1, v1, c1 * 1e6, r1 if case in (2, 4) else r2, v2, c2 * 1e6, 10.0))
    assert abs(pc / expected - 1.0) < a_part_per_billion


def test_zero_relative_velocity_is_flagged_not_raised(alfano):
    """PcCircle_UnitTest.m testZeroMissRelVelSingly: v2 = v1 gives NaN (CARA: a warning and NaN)."""
    cdm, r1, v1, c1, r2, v2, c2 = alfano[3]
    e = api.encounter(r1, v1, c1, r2, v1, c2, 10.0)
    assert e.status == api.status.DEGENERATE and np.isnan(api.pc2d(r1, v1, c1, r2, v1, c2, 10.0))


def test_omitron_test08_the_2d_pc_is_20_orders_below_the_truth():
    """Pc3D_Hall_UnitTest.m test2D3DDisagreementCase: 2-D Pc 2.2660816e-20 (0.1 %); the 2-D
    method is flagged invalid and both other methods give Pc ~ 1e-5 (CARA's Pc3D, with equinoctial
    covariances, 1.9271201e-05; safesep's Cartesian ones give 1.47e-05)."""
    cdm = api.read_cdm(DATA / "OmitronTestCase_Test08_3DNc.cdm")
    o1, o2 = cdm.objects
    c1, c2 = (api.covariance_to_inertial(o.cov_rtn, o.r_m, o.v_m_s) for o in (o1, o2))
    a = api.assess_conjunction(o1.r_m, o1.v_m_s, c1, o2.r_m, o2.v_m_s, c2, 20.0, 300.0, method="3d")
    assert abs(a.pc_2d / 2.2660816e-20 - 1.0) < one_permille
    assert not a.validity.valid and "3d" in a.valid_methods and a.recommended_method == "3d"
    assert 1e-5 < a.pc_3d < 1.927e-05


def test_coppola_bounds_of_cara_linear_conj_duration():
    """DistributedMatlab/ProbabilityOfCollision/Utils/LinearConjDuration.m, its documented case 1
    (Hall et al. 2018 Fig. 1): tau0, tau1, delt."""
    r1 = np.array([-9.842093647442480e+05, +3.931926264086390e+05, +6.991224004693392e+06])
    v1 = np.array([+4.883454112123840e+03, +5.689294308456769e+03, +3.665363038076542e+02])
    c1 = np.array([[+4.976052019427295e+04, +5.787056034675250e+04, +3.370244323972227e+03],
                   [+5.787056034675250e+04, +6.730871246008216e+04, +3.926688367496737e+03],
                   [+3.370244323972227e+03, +3.926688367496737e+03, +2.461405204706109e+02]])
    r2 = np.array([-9.839848654647591e+05, +3.936434850314705e+05, +6.991219473018020e+06])
    v2 = np.array([+1.509248147563707e+03, +7.373003029689082e+03, -1.492499807334025e+02])
    c2 = np.array([[+4.245099621043838e+04, +2.065963368930267e+05, -5.010043216505899e+03],
                   [+2.065963368930267e+05, +1.005872352933331e+06, -2.434884753961109e+04],
                   [-5.010043216505899e+03, -2.434884753961109e+04, +6.131211497491000e+02]])
    e = api.encounter(r1, v1, c1, r2, v2, c2, 20.0)
    np.testing.assert_allclose([e.tau0_s, e.tau1_s, e.validity_half_width_s],
                               [-3.420684860400457e-01, 3.904469210852202e-01, 7.325154071252660e-01], rtol=1e-9)


# --- Invariants and independent checks --------------------------------------------------------------------

def test_2d_pc_against_a_plain_numpy_quadrature_and_swapping_the_objects(alfano):
    """Foster's integral by a brute 2-D midpoint sum over the disk (10^6 cells) agrees; swapping
    primary and secondary leaves the Pc unchanged (r -> -r, v -> -v)."""
    cdm, r1, v1, c1, r2, v2, c2 = alfano[6]
    e = api.encounter(r1, v1, c1, r2, v2, c2, cdm.hbr_m)
    m, cp, R = e.miss_plane_m, e.cov_plane_m2, cdm.hbr_m
    g = (np.arange(1000) + 0.5) / 1000 * 2 * R - R
    x, z = np.meshgrid(g, g)
    d = np.stack([x - m[0], z - m[1]])
    inv = np.linalg.inv(cp)
    dens = np.exp(-0.5 * np.einsum("a...,ab,b...->...", d, inv, d)) / (2 * np.pi * np.sqrt(np.linalg.det(cp)))
    brute = float(np.sum(dens * (x * x + z * z <= R * R)) * (2 * R / 1000) ** 2)
    pc = float(api.pc2d(r1, v1, c1, r2, v2, c2, R))
    assert abs(pc / brute - 1.0) < one_permille
    assert float(api.pc2d(r2, v2, c2, r1, v1, c1, R)) == pytest.approx(pc, rel=1e-12)


def test_alfanos_maximum_pc_in_the_small_disk_limit():
    """For a disk small against the covariance, Pc(k) = R^2 / (2 k^2 sx sz) exp(-d^2 / 2k^2) is
    largest at k^2 = d^2 / 2, where it is R^2 / (e sx sz d^2) (Alfano 2005); batches of misses."""
    sx, sz = 300.0, 40.0
    miss = np.array([[1000.0, 300.0, 0.0], [0.0, 200.0, 150.0]])
    cp = np.diag([sx ** 2, sz ** 2])[:, :, None]
    pmax, k = max_pc_over_scale(miss, cp, 0.5)
    d = np.sqrt((miss[0] / sx) ** 2 + (miss[1] / sz) ** 2)
    np.testing.assert_allclose(pmax, 0.5 ** 2 / (math.e * sx * sz * d ** 2), rtol=1e-4)
    np.testing.assert_allclose(k, d / math.sqrt(2.0), rtol=1e-4)
    inside, k0 = max_pc_over_scale(np.array([1.0, 0.0]), np.diag([1e4, 1e4]), 5.0)
    assert inside == 1.0 and k0 == 0.0               # a miss inside the disk: Pc -> 1 as k -> 0
    curve = pc_against_scale(miss, cp, 0.5, [0.5, 1.0, 2.0])
    assert curve.shape == (3, 3) and np.all(curve <= pmax + 1e-15)


def test_the_window_propagation_matches_kepler_both_ways():
    """Two-body both ways from TCA: heyoka's states at -3000 s and +3000 s equal Kepler's equation
    (physics.kepler) to a millimetre, and a state propagated forward then backward returns."""
    kep = np.array([7.1e6, 0.01, 1.0, 0.3, 0.5, 2.0])
    r, v = api.keplerian_to_cartesian(kep)
    t = np.array([-3000.0, 0.0, 3000.0])
    r1, v1, r2, v2, st = propagate_window(r[:, None], v[:, None], r[:, None] + 1.0, v[:, None], t, two_body())
    n = math.sqrt(api.MU_EARTH_M3_S2 / kep[0] ** 3)
    for j, dt in enumerate(t):
        k = kep.copy()
        k[5] += n * dt
        rk, _ = api.keplerian_to_cartesian(k)
        assert np.linalg.norm(r1[:, 0, j] - rk) < 1e-3
    assert st[0] == 0 and np.allclose(r2[:, 0, 1] - r1[:, 0, 1], 1.0)


def test_an_npd_covariance_is_flagged(alfano):
    cdm, r1, v1, c1, r2, v2, c2 = alfano[1]
    bad = -np.eye(6)
    e = api.encounter(r1, v1, bad, r2, v2, bad, 15.0)
    assert e.status == api.status.NOT_POSITIVE_DEFINITE and np.isnan(e.mahalanobis)
