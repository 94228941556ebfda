#!/usr/bin/env python3
"""The Control RPC's lockstep rate from Python (goal: >= 5,000 ticks/s): a PD law in numpy
answering every tick of a paper-arm3 run on a running armbench-server.

    PYTHONPATH=build/client/python /usr/bin/python3 bench/control_rate.py \
        [SERVER] [TICKS]
"""
import sys
import time

import armbench

target = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1:50051"
ticks = int(sys.argv[2]) if len(sys.argv) > 2 else 20000
with armbench.Client(target) as client:
    for repeat in range(3):
        begin, cpu = time.perf_counter(), time.process_time()
        run = client.run_controller(lambda obs: -400.0 * obs.e - 40.0 * obs.de,
                                    preset="paper-arm3", summary_only=True,
                                    overrides={"options.duration": ticks * 1e-5})
        took, cpu = time.perf_counter() - begin, time.process_time() - cpu
        # Client CPU per tick (all of its threads): what the rate would be on an idle core.
        print(f"run {repeat}: {ticks} ticks in {took:.3f} s: {ticks / took:,.0f} ticks/s, "
              f"client CPU {1e6 * cpu / ticks:.0f} us/tick ({run.reason})")
