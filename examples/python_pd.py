#!/usr/bin/env python3
"""A PD law written in Python against the paper's proposed law on paper-arm3: the server runs
plant, faults, reference and metrics for both, so the numbers compare directly.

    PYTHONPATH=build/client/python /usr/bin/python3 examples/python_pd.py [SERVER] [DURATION]
"""
import sys

import armbench

target = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1:50051"
duration = {"options.duration": float(sys.argv[2])} if len(sys.argv) > 2 else {}
KP, KD = 400.0, 40.0


def pd(obs):  # u = −Kp·e − Kd·ė, at 1 kHz (options.control_period), held in between
    return -KP * obs.e - KD * obs.de


with armbench.Client(target) as client:
    runs = {"python_pd": client.run_controller(
        pd, preset="paper-arm3", overrides={"options.control_period": 1e-3, **duration})}
    runs.update(client.compare(["proposed"], preset="paper-arm3", overrides=duration))
print(f"{'metric':18s}" + "".join(f"{name:>14s}" for name in runs))
for metric in ("rms_e", "rms_e_post_fault", "max_abs_e_tail", "max_abs_u", "u_tv_rate"):
    print(f"{metric:18s}" + "".join(f"{r.metrics.get(metric, float('nan')):14.4g}"
                                    for r in runs.values()))
