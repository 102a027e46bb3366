#!/usr/bin/env python3
"""Reference loop-shaping numbers for sim-core's analysis::loop_shape, from python-control.

HOW TO RERUN
    cd sim-core/tests/golden
    python3 -m venv /tmp/gv && /tmp/gv/bin/pip install control==0.10.2 scipy numpy \
        && /tmp/gv/bin/python make_loop_shape_golden.py
    writes loop_shape_golden.json beside this file (sim-core/tests/loop_shape_golden.rs
    reads it).

WHAT IT COMPUTES
    For five plant/controller pairs (P, C), negative unity feedback, L = P C:
    - the Gang of Four S = 1/(1 + L), T = L/(1 + L), PS = P/(1 + L), CS = C/(1 + L) at a few
      frequencies (magnitudes, python-control frequency_response);
    - the peaks Ms = max |S(jw)| and Mt = max |T(jw)| and where they are;
    - control.disk_margins(L, omega, skew) for skew -1 (T), 0 (balanced), 1 (S): the disk
      margin alpha, the disk-based gain margin (dB) and phase margin (deg), worst case.
    An unbounded margin is written as the string "inf". The peaks are found on a dense logarithmic grid (200,000 points, 1e-4 to 1e4 rad/s) and
    refined with scipy's bounded scalar minimiser around the grid's best point, so they are
    the true suprema to about 1e-10; disk_margins is then evaluated on the grid plus the
    refined peak of |S + (skew - 1)/2|, which is where its worst case lies. Every closed loop
    is checked stable (its poles) before anything is written.
"""
import json
import os

import control
import numpy as np
from scipy.optimize import minimize_scalar

PAIRS = {
    # python-control's own disk-margin example: L = 25/(s^3 + 10 s^2 + 10 s + 10).
    "pc_example": (([25.0], [1.0, 10.0, 10.0, 10.0]), ([1.0], [1.0])),
    # Eq 5.5's channel (m per A) with a lead: lightly damped, crossover above the resonance.
    "resonant_lead": (([3.197], [1.0, 0.4902, 171.2]), ([400.0, 2000.0], [1.0, 50.0])),
    # An unstable plant held by a lead.
    "unstable": (([1.0], [1.0, -1.0]), ([10.0, 20.0], [1.0, 10.0])),
    # A non-minimum-phase plant under PI.
    "nonminimum_phase": (([-1.0, 2.0], [1.0, 4.0, 3.0]), ([0.8, 0.8], [1.0, 0.0])),
    # An integrating plant with a lead.
    "integrator_lead": (([1.0], [1.0, 1.0, 0.0]), ([2.0, 1.0], [1.0, 4.0])),
}

OMEGA = np.logspace(-4, 4, 200_001)
SAMPLE_OMEGA = [0.1, 0.5, 1.0, 2.0, 5.0, 13.0, 50.0]


def mag(sys, w):
    """|G(jw)| at the frequencies w."""
    return np.abs(np.squeeze(sys(1j * np.atleast_1d(np.asarray(w, dtype=float)))))


def peak(sys):
    """sup |G(jw)| and its frequency, grid then refined."""
    m = mag(sys, OMEGA)
    k = int(np.argmax(m))
    lo = OMEGA[max(k - 1, 0)]
    hi = OMEGA[min(k + 1, len(OMEGA) - 1)]
    if k in (0, len(OMEGA) - 1):
        return float(m[k]), float(OMEGA[k])
    r = minimize_scalar(lambda lw: -mag(sys, np.exp(lw))[()], bounds=(np.log(lo), np.log(hi)),
                        method="bounded", options={"xatol": 1e-13})
    w = float(np.exp(r.x))
    return float(max(-r.fun, m[k])), w


def finite_or_name(x):
    """JSON has no infinity: an unbounded margin is written as the string "inf"."""
    if isinstance(x, float) and np.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def main():
    out = {
        "python_control": control.__version__,
        "numpy": np.__version__,
        "sample_omega_rad_s": SAMPLE_OMEGA,
        "pairs": {},
    }
    for name, ((pn, pd), (cn, cd)) in PAIRS.items():
        P = control.tf(pn, pd)
        C = control.tf(cn, cd)
        L = P * C
        one = control.tf([1.0], [1.0])
        S = control.feedback(one, L)
        T = control.feedback(L, one)
        PS = control.feedback(P, C)
        CS = control.feedback(C, P)
        poles = control.poles(T)
        assert np.all(np.real(poles) < 0), (name, poles)
        ms, ms_w = peak(S)
        mt, mt_w = peak(T)
        disks = {}
        for skew in (-1.0, 0.0, 1.0):
            J = S + 0.5 * (skew - 1.0) * one
            jpk, jw = peak(J)
            grid = np.sort(np.append(OMEGA, jw))
            dm, dgm, dpm = control.disk_margins(L, grid, skew=skew)
            disks[str(skew)] = {
                "alpha": finite_or_name(float(dm)),
                "gain_margin_db": finite_or_name(float(dgm)),
                "phase_margin_deg": finite_or_name(float(dpm)),
                "omega_rad_s": jw,
            }
        out["pairs"][name] = {
            "plant": {"num": pn, "den": pd},
            "controller": {"num": cn, "den": cd},
            "ms": ms,
            "ms_omega_rad_s": ms_w,
            "mt": mt,
            "mt_omega_rad_s": mt_w,
            "disk": disks,
            "gang_of_four_mag": {
                "s": mag(S, SAMPLE_OMEGA).tolist(),
                "t": mag(T, SAMPLE_OMEGA).tolist(),
                "ps": mag(PS, SAMPLE_OMEGA).tolist(),
                "cs": mag(CS, SAMPLE_OMEGA).tolist(),
            },
        }
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "loop_shape_golden.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    print("wrote", path)


if __name__ == "__main__":
    main()
