#!/usr/bin/env python3
"""The Control RPC's lockstep rate from Python (goal: >= 8,000 ticks/s): a PD law in numpy
answering every tick of a paper-arm3 run on a running armbench-server; then the batched
lockstep (armbench.Hold: the law computes u every HOLD ticks and says so, so only those ticks
make a round trip). Ticks/s counts every control tick the run applied.

    PYTHONPATH=build/client/python /usr/bin/python3 bench/control_rate.py \
        [SERVER] [TICKS] [HOLD]
"""
import sys
import time

import armbench

target = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1:50051"
ticks = int(sys.argv[2]) if len(sys.argv) > 2 else 20000
hold = int(sys.argv[3]) if len(sys.argv) > 3 else 10


def pd(obs):
    return -400.0 * obs.e - 40.0 * obs.de


def held_pd(obs):
    return armbench.Hold(pd(obs), hold - 1)


with armbench.Client(target) as client:
    for repeat in range(3):
        for name, law in (("lockstep", pd), (f"batched, hold {hold}", held_pd)):
            begin, cpu = time.perf_counter(), time.process_time()
            run = client.run_controller(law, preset="paper-arm3", summary_only=True,
                                        overrides={"options.duration": ticks * 1e-5})
            took, cpu = time.perf_counter() - begin, time.process_time() - cpu
            # Client CPU per tick (all of its threads): what the rate would be on an idle core.
            print(f"run {repeat} {name}: {ticks} ticks in {took:.3f} s: {ticks / took:,.0f} "
                  f"ticks/s, client CPU {1e6 * cpu / ticks:.0f} us/tick ({run.reason})",
                  flush=True)
