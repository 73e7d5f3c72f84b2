"""The normalized metabolic rate f_ME (Krishnaswamy et al. 2011 form; Luo et al. 2022 eqs. 12–13),
and the cited constants of the Umberger (2003/2010) and Bhargava (2004) energy models.

Used by :class:`exotendon.energy.Luo2022Metabolic`, ``Umberger2010Metabolic`` and
``Bhargava2004Metabolic`` (docs/energy.md).

Examples
--------
>>> round(float(metabolic_rate(0.0)), 12)
0.07
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._common import FloatArray, as_float, out

__all__ = [
    "METABOLIC_SHORTENING_A", "METABOLIC_SHORTENING_B", "METABOLIC_SHORTENING_C",
    "METABOLIC_LENGTHENING_D", "METABOLIC_LENGTHENING_E", "METABOLIC_LENGTHENING_G",
    "METABOLIC_LENGTHENING_H", "metabolic_rate", "metabolic_rate_derivative",
    "MUSCLE_DENSITY", "OPENSIM_PROBE_SPECIFIC_TENSION", "DEFAULT_SLOW_TWITCH",
    "UCHIDA2016_SLOW_TWITCH_ILIOPSOAS", "UCHIDA2016_SLOW_TWITCH_RECTUS_FEMORIS",
    "UCHIDA2016_SLOW_TWITCH_GLUTEUS_MAXIMUS", "UCHIDA2016_SLOW_TWITCH_SEMIMEMBRANOSUS",
    "UCHIDA2016_SLOW_TWITCH_SEMITENDINOSUS", "UCHIDA2016_SLOW_TWITCH_BICEPS_FEMORIS_LH",
    "RAJAGOPAL2016_HAMSTRING_FMAX", "UCHIDA2016_SLOW_TWITCH_HAMSTRINGS",
    "UMBERGER_AEROBIC_FACTOR", "UMBERGER_AM_FAST", "UMBERGER_AM_BASE", "UMBERGER_AM_EXPONENT",
    "UMBERGER_AM_LENGTH_FLOOR", "UMBERGER_SHORTENING_ST", "UMBERGER_SHORTENING_FT",
    "UMBERGER_VMAX_RATIO_FT_ST", "UMBERGER_MAX_SHORTENING_HEAT", "UMBERGER2003_LENGTHENING_FACTOR",
    "UMBERGER2010_LENGTHENING_FACTOR", "MINIMUM_HEAT_RATE", "BHARGAVA_ACTIVATION_ST",
    "BHARGAVA_ACTIVATION_FT", "BHARGAVA_MAINTENANCE_ST", "BHARGAVA_MAINTENANCE_FT",
    "BHARGAVA_MAINTENANCE_LENGTH_X", "BHARGAVA_MAINTENANCE_LENGTH_Y",
    "BHARGAVA_SHORTENING_COEFFICIENT",
]


# ---------------------------------------------------------------------------------------------
# Metabolic curve (Krishnaswamy et al. 2011 form; Luo et al. 2022 eqs. 12-13; docs/science.md)
# ---------------------------------------------------------------------------------------------
#: Shortening branch f_ME = A - B exp(-C ṽ), ṽ ≥ 0.
METABOLIC_SHORTENING_A = 0.23
METABOLIC_SHORTENING_B = 0.16
METABOLIC_SHORTENING_C = 8.0
#: Lengthening branch f_ME = D - E ṽ + G exp(H ṽ), ṽ < 0.
METABOLIC_LENGTHENING_D = 0.01
METABOLIC_LENGTHENING_E = 0.11
METABOLIC_LENGTHENING_G = 0.06
METABOLIC_LENGTHENING_H = 23.0


# ---------------------------------------------------------------------------------------------
# metabolic curve (shared by both sets)
# ---------------------------------------------------------------------------------------------
def metabolic_rate(normalized_fiber_velocity: Any) -> FloatArray:
    """Normalized metabolic rate f_ME (Krishnaswamy et al. 2011 form; Luo et al. 2022 eq. 13).

    ṽ ≥ 0 (shortening): 0.23 - 0.16 exp(-8 ṽ); ṽ < 0 (lengthening): 0.01 - 0.11 ṽ + 0.06 exp(23 ṽ).
    Both branches give 0.07 at ṽ = 0 (continuous; slopes 1.28 vs 1.27, a small kink). Metabolic
    power is P_ME = a F_max V_max f_ME(ṽ) (docs/science.md, eq. 12). The minimum, ≈0.0269, is in
    lengthening at ṽ = ln(0.11/1.38)/23 ≈ -0.110.

    Parameters
    ----------
    normalized_fiber_velocity : array_like
        ṽ [1], positive in shortening.

    Returns
    -------
    numpy.ndarray
        f_ME [1], same shape as the input.

    Examples
    --------
    >>> round(float(metabolic_rate(0.0)), 12)
    0.07
    """
    v = as_float(normalized_fiber_velocity, "normalized_fiber_velocity")
    vs = np.maximum(v, 0.0)
    vl = np.minimum(v, 0.0)
    short = METABOLIC_SHORTENING_A - METABOLIC_SHORTENING_B * np.exp(-METABOLIC_SHORTENING_C * vs)
    long_ = (
        METABOLIC_LENGTHENING_D
        - METABOLIC_LENGTHENING_E * vl
        + METABOLIC_LENGTHENING_G * np.exp(METABOLIC_LENGTHENING_H * vl)
    )
    return out(np.where(v >= 0.0, short, long_))


def metabolic_rate_derivative(normalized_fiber_velocity: Any) -> FloatArray:
    """Derivative df_ME/dṽ of :func:`metabolic_rate`.

    ṽ ≥ 0: 1.28 exp(-8 ṽ); ṽ < 0: -0.11 + 1.38 exp(23 ṽ) (right value 1.28 returned at 0).

    Parameters
    ----------
    normalized_fiber_velocity : array_like
        ṽ [1], positive in shortening.

    Returns
    -------
    numpy.ndarray
        df_ME/dṽ [1], same shape as the input.

    Examples
    --------
    >>> round(float(metabolic_rate_derivative(0.0)), 12)
    1.28
    """
    v = as_float(normalized_fiber_velocity, "normalized_fiber_velocity")
    vs = np.maximum(v, 0.0)
    vl = np.minimum(v, 0.0)
    short = (
        METABOLIC_SHORTENING_B
        * METABOLIC_SHORTENING_C
        * np.exp(-METABOLIC_SHORTENING_C * vs)
    )
    long_ = -METABOLIC_LENGTHENING_E + METABOLIC_LENGTHENING_G * METABOLIC_LENGTHENING_H * np.exp(
        METABOLIC_LENGTHENING_H * vl
    )
    return out(np.where(v >= 0.0, short, long_))




# ---------------------------------------------------------------------------------------------
# Constants of the Umberger (2003, 2010) and Bhargava (2004) muscle energy models
# (exotendon.energy.Umberger2010Metabolic / Bhargava2004Metabolic; docs/energy.md)
# ---------------------------------------------------------------------------------------------
#: Density of mammalian skeletal muscle [kg/m³] (Mendez & Keys 1960; the value of Umberger et
#: al. 2003 and of OpenSim's metabolics probes).
MUSCLE_DENSITY = 1059.7
#: Specific tension [Pa] of OpenSim's metabolics probes (their default; Umberger et al. 2003
#: used it with Delp-type F_max). exotendon's muscle mass uses the tension of its own F_max
#: instead (docs/energy.md): parameters.SPECIFIC_TENSION_ARNOLD2010.
OPENSIM_PROBE_SPECIFIC_TENSION = 0.25e6
#: Slow-twitch fibre fraction per muscle (Johnson et al. 1973 autopsy data as compiled by
#: Uchida et al. 2016, Table S1, for the Rajagopal/gait models; 0.5 where no data exist).
UCHIDA2016_SLOW_TWITCH_ILIOPSOAS = 0.50  # iliacus 0.50, psoas 0.50 (no data)
UCHIDA2016_SLOW_TWITCH_RECTUS_FEMORIS = 0.3865
UCHIDA2016_SLOW_TWITCH_GLUTEUS_MAXIMUS = 0.55
UCHIDA2016_SLOW_TWITCH_SEMIMEMBRANOSUS = 0.4925
UCHIDA2016_SLOW_TWITCH_SEMITENDINOSUS = 0.425
UCHIDA2016_SLOW_TWITCH_BICEPS_FEMORIS_LH = 0.5425
#: F_max of the hamstring parts [N] that weight their lumped fraction (Rajagopal et al. 2016,
#: semimem_r, semiten_r, bflh_r of the scaled walking model), as the lumped l0 is weighted.
RAJAGOPAL2016_HAMSTRING_FMAX = (2200.99, 591.30, 1313.18)
#: Lumped hamstrings: F_max-weighted mean of the three parts (≈ 0.4988).
UCHIDA2016_SLOW_TWITCH_HAMSTRINGS = sum(
    f * w for f, w in zip((UCHIDA2016_SLOW_TWITCH_SEMIMEMBRANOSUS, UCHIDA2016_SLOW_TWITCH_SEMITENDINOSUS,
                           UCHIDA2016_SLOW_TWITCH_BICEPS_FEMORIS_LH), RAJAGOPAL2016_HAMSTRING_FMAX)
) / sum(RAJAGOPAL2016_HAMSTRING_FMAX)
#: Slow-twitch fraction of a muscle without data (Uchida et al. 2016; OpenSim's default).
DEFAULT_SLOW_TWITCH = 0.5

# Umberger et al. 2003 (Comput Methods Biomech Biomed Eng 6:99-111), with Umberger 2010
# (J R Soc Interface 7:1329-40) and the OpenSim 4 implementation (Uchida et al. 2016).
#: Aerobic scaling factor S (Umberger et al. 2003: 1.5 for aerobic activity).
UMBERGER_AEROBIC_FACTOR = 1.5
#: Activation-maintenance heat at full activation [W/kg]: 128·(fast fraction) + 25.
UMBERGER_AM_FAST = 128.0
UMBERGER_AM_BASE = 25.0
#: Activation exponent of the activation-maintenance heat (A^0.6).
UMBERGER_AM_EXPONENT = 0.6
#: Above l0 the activation-maintenance heat is (0.4 + 0.6 f_L) of its value.
UMBERGER_AM_LENGTH_FLOOR = 0.4
#: Shortening heat coefficients [W/kg per (l0/s)]: α_ST = 100 / V_max,ST, α_FT = 153 / V_max,FT,
#: with V_max,FT = V_max and V_max,ST = V_max / 2.5.
UMBERGER_SHORTENING_ST = 100.0
UMBERGER_SHORTENING_FT = 153.0
UMBERGER_VMAX_RATIO_FT_ST = 2.5
#: Upper limit of the slow-twitch shortening heat [W/kg] (Umberger et al. 2003).
UMBERGER_MAX_SHORTENING_HEAT = 100.0
#: Lengthening heat α_L = k α_ST: k = 0.3 (Umberger et al. 2003), 4.0 (Umberger 2010, with
#: the negative mechanical work counted).
UMBERGER2003_LENGTHENING_FACTOR = 0.3
UMBERGER2010_LENGTHENING_FACTOR = 4.0
#: The heat rate (activation-maintenance + shortening) of a muscle never falls below this [W/kg]
#: (Umberger et al. 2003, p. 104).
MINIMUM_HEAT_RATE = 1.0

# Bhargava et al. 2004 (J Biomech 37:81-88), as OpenSim's Bhargava2004MuscleMetabolicsProbe.
#: Activation heat constants [W/kg], slow and fast twitch.
BHARGAVA_ACTIVATION_ST = 40.0
BHARGAVA_ACTIVATION_FT = 133.0
#: Maintenance heat constants [W/kg], slow and fast twitch.
BHARGAVA_MAINTENANCE_ST = 74.0
BHARGAVA_MAINTENANCE_FT = 111.0
#: Fibre-length dependence of the maintenance heat: piecewise linear through these (l̃, g)
#: points, constant outside (Bhargava et al. 2004 Fig. 2; OpenSim's default curve).
BHARGAVA_MAINTENANCE_LENGTH_X = (0.0, 0.5, 1.0, 1.5, 2.0)
BHARGAVA_MAINTENANCE_LENGTH_Y = (0.5, 0.5, 1.0, 0.0, 0.0)
#: Shortening heat α = 0.25 F_M in shortening, 0 in lengthening (Bhargava et al. 2004, the
#: force-independent option that is OpenSim's default).
BHARGAVA_SHORTENING_COEFFICIENT = 0.25
