#!/usr/bin/env python3
"""The Control RPC from Python on a running armbench-server, in one run per repeat:
- the lockstep rate (goal: >= 8,000 ticks/s): a PD law in numpy answering every tick of a
  paper-arm3 run; then the batched lockstep (armbench.Hold: the law computes u every HOLD ticks
  and says so, so only those ticks make a round trip). Ticks/s counts every tick applied;
- a 1 kHz law (control_period 1e-3, 100 physics steps per tick, 0.5 s) against the built-in pd
  over the same request (goal: within 1.5x its wall time plus one lockstep round trip per tick).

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
            if law is pd:
                lockstep_took = took
            # Client CPU per tick (all of its threads): what the rate would be on an idle core.
            print(f"run {repeat} {name}: {ticks} ticks in {took:.3f} s: {ticks / took:,.0f} "
                  f"ticks/s, client CPU {1e6 * cpu / ticks:.0f} us/tick ({run.reason})",
                  flush=True)
        # The 1 kHz law beside the built-in pd, and the goal's bound from this repeat's rate.
        one_khz = {"options.duration": 0.5, "options.control_period": 1e-3}
        begin = time.perf_counter()
        client.simulate(preset="paper-arm3", controller="pd", overrides=one_khz,
                        summary_only=True)
        built_in = time.perf_counter() - begin
        begin = time.perf_counter()
        law_run = client.run_controller(pd, preset="paper-arm3", summary_only=True,
                                        overrides=one_khz)
        law = time.perf_counter() - begin
        rate = ticks / lockstep_took
        bound = 1.5 * built_in + 500 / rate
        print(f"run {repeat} 1 kHz law: {law:.3f} s vs built-in pd {built_in:.3f} s "
              f"({law / built_in:.2f}x); goal 1.5 x pd + 500 round trips at {rate:,.0f}/s = "
              f"{bound:.3f} s: {law / bound:.2f} of it ({law_run.reason})", flush=True)
