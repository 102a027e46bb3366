#!/usr/bin/env python3
"""Independent reference for sim_core::spectrum::amplitude_spectrum: scipy.signal.periodogram.

WHAT IT COMPUTES
    For three fixed signals, the one-sided spectrum of scipy.signal.periodogram with
    detrend="constant" (the mean removed), a symmetric Hann window (or none), zero-padding to
    nfft, and scaling="spectrum" (P_k = |Y_k|^2 / (sum w)^2, doubled except at DC and
    Nyquist), turned into amplitudes: A_k = sqrt(2 P_k) inside, sqrt(P_k) at DC and Nyquist --
    the definition sim-core uses (a bin-centred sine of amplitude A reads A).
    The signals themselves are stored too, so the Rust side needs no random generator.

HOW TO RERUN
    cd sim-core/tests/golden
    python3 -m venv /tmp/gv && /tmp/gv/bin/pip install numpy==2.4.6 scipy==1.17.1 \
        && /tmp/gv/bin/python make_spectrum_golden.py
"""
import json
import numpy as np
from scipy import signal


def amplitudes(y, dt, window, nfft):
    n = len(y)
    w = signal.windows.hann(n, sym=True) if window == "hann" else np.ones(n)
    f, p = signal.periodogram(y, fs=1.0 / dt, window=w, nfft=nfft, detrend="constant",
                              return_onesided=True, scaling="spectrum")
    a = np.sqrt(2.0 * p)
    a[0] = np.sqrt(p[0])
    a[-1] = np.sqrt(p[-1])
    return f, a


def main():
    rng = np.random.default_rng(20261215)
    cases = []
    # 1. A decaying 2.08 Hz oscillation about an offset (a step-disturbance response), 1 kHz,
    #    Hann, padded to 16384.
    dt = 1e-3
    t = np.arange(3000) * dt
    y = 0.7 + 0.5 * np.exp(-0.4 * t) * np.cos(2 * np.pi * 2.08 * t + 0.3)
    cases.append(("decaying-oscillation", y, dt, "hann", 16384, 1000))
    # 2. Two sines and noise, 100 Hz, Hann, no padding beyond a power of two.
    dt = 0.01
    t = np.arange(1024) * dt
    y = (np.sin(2 * np.pi * 3.0 * t) + 0.2 * np.sin(2 * np.pi * 17.5 * t + 1.0)
         + 0.05 * rng.standard_normal(t.size))
    cases.append(("two-sines-and-noise", y, dt, "hann", 1024, None))
    # 3. A chirp, rectangular window, padded twice.
    dt = 2e-3
    t = np.arange(512) * dt
    y = signal.chirp(t, f0=1.0, t1=t[-1], f1=60.0)
    cases.append(("chirp-rectangular", y, dt, "rectangular", 1024, None))
    out = []
    for name, y, dt, window, nfft, keep in cases:
        f, a = amplitudes(y, dt, window, nfft)
        if keep is not None:
            f, a = f[:keep], a[:keep]
        out.append({
            "name": name, "dt_s": dt, "window": window, "nfft": nfft,
            "y": [float(v) for v in y],
            "freq_hz": [float(v) for v in f],
            "amplitude": [float(v) for v in a],
        })
        print(f"{name}: {len(y)} samples, nfft {nfft}, peak {f[np.argmax(a[1:]) + 1]:.4f} Hz")
    with open("spectrum.json", "w") as fh:
        json.dump({"generator": "scipy " + __import__("scipy").__version__ +
                   ", numpy " + np.__version__, "cases": out}, fh)


if __name__ == "__main__":
    main()
