"""The book's reference models (Jategaonkar, Flight Vehicle System Identification, 2nd ed.)
as StateSpaceModels, and readers of its data files in ../shared/reference-data (never copied)."""
import math

import numpy as np

import alexcore as ac

# HFB-320 longitudinal (the book's test case 4); constants from reference-data/README.md.
G, S_M, SC_IY, FEIYLT, V0, MASS, SIGMA_T, RHO, CBAR = (9.80665, 4.02800e-3, 8.00270e-4, -7.01530e-6, 104.67,
                                                       7472.0, 0.0524, 0.7920, 1.215)
HFB_START = dict(CD0=5.67516e-3, CDV=7.72612e-3, CDa=0.674256, CL0=-0.318267, CLV=0.260317, CLa=5.37576,
                 Cm0=4.98218e-2, CmV=1.89182e-2, Cma=-0.498586, Cmq=-25.8439, Cmde=-0.990687)
HFB_X0 = [106.023, 0.111685, 0.104887, -0.00332659]


def _hfb_coefficients(x, u, p):
    V, alpha, theta, q = x
    de, F = u
    qbar = 0.5 * RHO * V * V
    CD = p.CD0 + p.CDV * V / V0 + p.CDa * alpha
    CL = p.CL0 + p.CLV * V / V0 + p.CLa * alpha
    Cm = p.Cm0 + p.CmV * V / V0 + p.Cma * alpha + p.Cmq * q * CBAR / V0 + p.Cmde * de
    return V, alpha, theta, q, F, qbar, CD, CL, Cm


def _hfb_f(t, x, u, p):
    V, alpha, theta, q, F, qbar, CD, CL, Cm = _hfb_coefficients(x, u, p)
    return [-S_M * qbar * CD + F * math.cos(alpha + SIGMA_T) / MASS + G * math.sin(alpha - theta),
            -S_M * qbar * CL / V - F * math.sin(alpha + SIGMA_T) / (MASS * V) + q + G * math.cos(alpha - theta) / V,
            q,
            SC_IY * qbar * Cm + FEIYLT * F]


def _hfb_h(t, x, u, p):
    V, alpha, theta, q, F, qbar, CD, CL, Cm = _hfb_coefficients(x, u, p)
    CX = CL * math.sin(alpha) - CD * math.cos(alpha)
    CZ = -CL * math.cos(alpha) - CD * math.sin(alpha)
    return [V, alpha, theta, q, SC_IY * qbar * Cm + FEIYLT * F,
            S_M * qbar * CX + F * math.cos(SIGMA_T) / MASS, S_M * qbar * CZ - F * math.sin(SIGMA_T) / MASS]


def hfb320_model(parameters=None):
    return ac.StateSpaceModel(states=["V", "alpha", "theta", "q"], inputs=["de", "F"],
                              outputs=["V", "alpha", "theta", "q", "qdot", "ax", "az"],
                              parameters=parameters or HFB_START, f=_hfb_f, h=_hfb_h, x0=HFB_X0)


def hfb320_data(shared):
    """t, u = [de, F], y = [V, alpha, theta, q, qdot, ax, az] of hfb320_1_10.asc."""
    d = np.loadtxt(shared / "reference-data" / "hfb320" / "hfb320_1_10.asc")
    return d[:, 0], d[:, [1, 3]], d[:, 4:11]


# y13aus: linear lateral-directional model (the book's chapter-5 test case 2), states p, r;
# inputs aileron, rudder, lateral velocity v; outputs pdot, rdot, ay, p, r with biases.
Y13_START = dict(Lp=-6.7, Lr=1.83, Lda=-18.3, Ldr=0.43, Lv=-0.114,
                 Np=-0.906, Nr=-0.665, Nda=-0.66, Ndr=-2.82, Nv=0.0069,
                 Yp=-0.64, Yr=1.30, Yda=-1.40, Ydr=2.79, Yv=-0.193,
                 bxp=0.08, bxr=-0.089, bpdot=0.08, brdot=-0.089, bay=0.044, bp=-0.0034, br=-0.0015)
Y13_DERIVATIVES = [k for k in Y13_START if not k.startswith("b")]


def _y13_rates(x, u, p):
    (pr, r), (da, dr, v) = x, u
    return (p.Lp * pr + p.Lr * r + p.Lda * da + p.Ldr * dr + p.Lv * v,
            p.Np * pr + p.Nr * r + p.Nda * da + p.Ndr * dr + p.Nv * v)


def _y13_f(t, x, u, p):
    pdot, rdot = _y13_rates(x, u, p)
    return [pdot + p.bxp, rdot + p.bxr]


def _y13_h(t, x, u, p):
    (pr, r), (da, dr, v) = x, u
    pdot, rdot = _y13_rates(x, u, p)
    ay = p.Yp * pr + p.Yr * r + p.Yda * da + p.Ydr * dr + p.Yv * v
    return [pdot + p.bpdot, rdot + p.brdot, ay + p.bay, pr + p.bp, r + p.br]


def y13aus_model():
    return ac.StateSpaceModel(states=["p", "r"], inputs=["da", "dr", "v"], outputs=["pdot", "rdot", "ay", "p", "r"],
                              parameters=Y13_START, f=_y13_f, h=_y13_h, x0=[0.0, 0.0])


def y13aus_data(shared):
    """t (from 0), u = [da, dr, v] (columns 17-19), y = [pdot, rdot, ay, p, r] with turbulence (12-16)."""
    d = np.loadtxt(shared / "reference-data" / "y13aus" / "y13aus_da1.asc")
    return d[:, 0] - d[0, 0], d[:, 16:19], d[:, 11:16]
