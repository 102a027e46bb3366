#!/usr/bin/env python3
"""Reference difference equations for sim-core's controller discretisation
(sim_core::control::digital), from scipy.signal.cont2discrete.

HOW TO RERUN
    cd sim-core/tests/golden
    python3 -m venv /tmp/gv && /tmp/gv/bin/pip install scipy numpy \
        && /tmp/gv/bin/python make_discrete_golden.py
    writes discrete_golden.json beside this file (sim-core/tests/discrete_golden.rs reads it).

WHAT IT COMPUTES
    For the five Table 5.6 lead-lag controllers, a stabilising lead-lag and a PID, at
    100 Hz and 1 kHz: the ZOH equivalent (method "zoh"), plain Tustin (method "bilinear")
    and Tustin pre-warped at 2 Hz and 20 Hz. cont2discrete has no pre-warping option; the
    pre-warped rule s = K (z - 1)/(z + 1) with K = w / tan(w T / 2) is the bilinear rule of
    the sample time T' = 2 / K, so it is computed as "bilinear" at T'. Coefficients are
    descending powers of z (b0 z^n + ... ) / (z^n + a1 z^(n-1) + ...), normalised a0 = 1.
"""
import json
import math
import os

import numpy as np
import scipy
from scipy.signal import cont2discrete

CONTROLLERS = {
    "ise": ([1.0, -145.0307, 1333.8766], [1.0, 6.7962, 7.6070]),
    "iae": ([1.0, -534.0980, 952.1692], [1.0, 16.1885, 5.2866]),
    "itse": ([1.0, -171.5447, 1099.6842], [1.0, 9.3915, 5.9650]),
    "itae": ([1.0, -235.0936, 620.5162], [1.0, 17.9969, 3.4022]),
    "hinf": ([1.0, -179.7883, -1389.2], [1.0, 5.6299, 0.5125]),
    "leadlag": ([1.0, 20.0, 100.0], [1.0, 40.0, 400.0]),
    # kp + ki/s + kd s/(tf s + 1) with kp 2, ki 5, kd 0.1, tf 0.01, as sim-core's Pid writes it.
    "pid": ([2.0 * 0.01 + 0.1, 2.0 + 5.0 * 0.01, 5.0], [0.01, 1.0, 0.0]),
}


def discretise(num, den, dt, method, prewarp_hz=None):
    if prewarp_hz is not None:
        w = 2.0 * math.pi * prewarp_hz
        dt = 2.0 * math.tan(0.5 * w * dt) / w
    b, a, _ = cont2discrete((num, den), dt, method=method)
    b = np.atleast_1d(np.squeeze(b))
    a = np.atleast_1d(a)
    b = np.concatenate([np.zeros(len(a) - len(b)), b])
    return (b / a[0]).tolist(), (a / a[0]).tolist()


cases = []
for name, (num, den) in CONTROLLERS.items():
    for rate in [100.0, 1000.0]:
        dt = 1.0 / rate
        for method, prewarp in [("zoh", None), ("bilinear", None), ("bilinear", 2.0),
                                ("bilinear", 20.0)]:
            b, a = discretise(num, den, dt, method, prewarp)
            cases.append({
                "controller": name, "num": num, "den": den, "dt_s": dt,
                "method": "zoh" if method == "zoh" else "tustin",
                "prewarp_hz": prewarp, "b": b, "a": a,
            })

out = {"generator": f"scipy {scipy.__version__} signal.cont2discrete", "cases": cases}
path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "discrete_golden.json")
with open(path, "w") as f:
    json.dump(out, f, indent=1)
print(f"{len(cases)} cases -> {path}")
