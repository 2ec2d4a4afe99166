"""Physical constants, SI units, each with its source.

>>> round(MU_EARTH_M3_S2 / 1e14, 9)
3.986004418
"""

#: Earth's gravitational parameter GM [m^3/s^2]. IERS Conventions (2010), Table 1.1;
#: also the WGS-84 / EGM96 value, and the one fixed by the safesep SPEC.
MU_EARTH_M3_S2 = 3.986004418e14

#: Earth's equatorial radius [m]. WGS-84 (NIMA TR8350.2, 3rd ed., Table 3.1).
R_EARTH_M = 6378137.0

#: Earth's unnormalised second zonal harmonic J2 [-]. EGM96 / EGM2008 (-C20 unnormalised);
#: the value fixed by the safesep SPEC.
J2_EARTH = 1.08262668e-3

#: One arcsecond [rad].
ARCSEC_RAD = 3.141592653589793 / (180.0 * 3600.0)

#: One degree [rad].
DEG_RAD = 3.141592653589793 / 180.0

#: Seconds in one (SI) day [s].
SECONDS_PER_DAY = 86400.0

#: One gram per cubic kilometre in kg/m^3: the paper's density unit (Notation, rho [g/km^3]).
G_PER_KM3_KG_M3 = 1e-3 / 1e9

#: Standard acceleration of gravity g0 [m/s^2], exact by definition (3rd CGPM, 1901); the g0 of
#: the specific impulse (Isp [s] = exhaust speed / g0).
STANDARD_GRAVITY_M_S2 = 9.80665
