#!/usr/bin/env python3
"""The armbench Python module (client/python/armbench) against a real armbench-server on a free
loopback port: simulate, compare and run_controller, their errors, and examples/python_pd.py."""
import math
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

import armbench
from server_process import start_server

server_binary, example = sys.argv[1], sys.argv[2]
server, port = start_server(server_binary, "--workers", "2")
passed = 0


def check(name, condition, detail=""):
    global passed
    assert condition, f"{name}: {detail}"
    passed += 1


def expect_error(name, code, text, call):
    try:
        call()
    except armbench.ArmbenchError as error:
        check(name, error.code == code and text in error.details, f"{error}")
        return error
    raise AssertionError(f"{name}: no error")


try:
    target = f"127.0.0.1:{port}"
    client = armbench.Client(target)

    # simulate: one array per signal of the header, samples × width.
    run = client.simulate(preset="paper-arm3", controller="proposed_known",
                          overrides={"options.duration": 0.5})
    check("completed", run.reason == "completed", run)
    # paper-arm3: dt 1e-5, decimation 100 → 0.5 s gives 500 samples of 3 joints.
    for signal in run.header.signals:
        check(f"shape of {signal.name}", run[signal.name].shape == (500, signal.width),
              run[signal.name].shape)
    check("e = q - q_ref", np.array_equal(run["e"], run["q"] - run["q_ref"]))
    check("samples", run.summary.samples == 500)
    check("metrics", "rms_e_pre_fault" in run.metrics and math.isfinite(run.metrics["rms_e"]))
    # The signals and metrics as the server's tables and the law declare them, with units.
    check("declared signals", "s" in run.signals and "theta_hat" in run.signals
          and "zeta" not in run.signals, list(run.signals))
    check("units", run.units["q"] == "rad" and run.units["u_a"] == "N·m", run.units)
    check("metric info", run.metric_info["rms_e"].unit == "rad"
          and run.metric_info["rms_e"].lower_is_better
          and not run.metric_info["max_theta_hat"].lower_is_better
          and set(run.metrics) <= set(run.metric_info), sorted(run.metric_info))
    check("resolved scenario", run.scenario["options"]["duration"] == 0.5
          and "proposed_known" in run.scenario["controller"], run.scenario["options"])

    # A scenario file and overrides mean what they mean in the CLI (the server applies both).
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
        f.write("preset: paper-arm3\ncontroller:\n  pd: {kp: 100}\nfaults: {polarity: positive}\n"
                "options: {duration: 0.3}\n")
    run = client.simulate(scenario=f.name, overrides=["options.duration=0.1",
                                                      "faults.actuators.1.segments.0.rho=0.25"])
    os.unlink(f.name)
    check("file + overrides", run.scenario["controller"]["pd"]["kp"] == 100
          and run.scenario["faults"]["polarity"] == "POLARITY_POSITIVE"
          and run.scenario["faults"]["actuators"][1]["segments"][0]["rho"] == "0.25"
          and len(run.scenario["faults"]["actuators"]) == 3
          and run["t"].shape == (100, 1), run.scenario)
    # Stage faults in a scenario file: the law reads q_meas, recorded beside the true q.
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
        f.write("preset: paper-arm3\ncontroller:\n  pd: {}\nfaults:\n  sensor_faults:\n"
                "    - {joint: 1, signal: q, bias: {bias: 0.05}}\n  actuator_faults:\n"
                "    - {joint: 2, delay: {tau: 0.00002}}\noptions: {duration: 0.05}\n")
    run = client.simulate(scenario=f.name)
    os.unlink(f.name)
    check("stage faults", run.scenario["faults"]["sensor_faults"][0]["signal"] == "SENSED_SIGNAL_Q"
          and run.scenario["faults"]["actuator_faults"][0]["delay"]["tau"] == 0.00002
          and abs(run["q_meas"][-1, 0] - run["q"][-1, 0] - 0.05) < 1e-12, run.scenario["faults"])
    expect_error("noise std below zero", "INVALID_ARGUMENT",
                 "faults.sensor_faults[0].noise.std: must be >= 0, got -0.1",
                 lambda: client.simulate(preset="paper-arm3", scenario={
                     "faults": {"sensor_faults": [{"joint": 1, "signal": "q",
                                                   "noise": {"std": -0.1}}]},
                     "options": {"duration": 0.01}}))
    check("pd declares no signals", "s" not in run.signals and "theta_hat" not in run.signals,
          list(run.signals))
    expect_error("bad path", "INVALID_ARGUMENT", "set[1]: options.durration: no such field",
                 lambda: client.simulate(preset="paper-arm3",
                                         overrides={"options.duration": 0.1,
                                                    "options.durration": 1}))
    expect_error("parameter of another Nussbaum kind", "INVALID_ARGUMENT",
                 "controller.proposed.nussbaum.a: applies only when nussbaum.kind is exp_sq_cos",
                 lambda: client.simulate(preset="paper-mimo2", controller="proposed",
                                         overrides=["controller.proposed.nussbaum.kind=zeta2_sin",
                                                    "controller.proposed.nussbaum.a=0.2"]))
    models = client.models()
    check("bundled models", models["panda"].dof == 7 and models["ur5"].dof == 6
          and models["panda"].joints[0].name == "panda_joint1", list(models))
    expect_error("bad preset", "INVALID_ARGUMENT", "no-such-preset",
                 lambda: client.simulate(preset="no-such-preset"))

    # compare: controller.NAME paths reach the run of NAME only.
    runs = client.compare(["proposed", "pd"], preset="paper-mimo2",
                          overrides={"options.duration": 0.2, "controller.pd.kp": 123})
    check("compare labels", list(runs) == ["proposed", "pd"])
    check("compare overrides", runs["pd"].scenario["controller"]["pd"]["kp"] == 123
          and "pd" not in runs["proposed"].scenario["controller"])
    check("compare arrays", runs["proposed"]["q"].shape[1] == 2)

    # A diverged run's end at full rate: run.tail, shaped as run.signals, its last steps at
    # spacing dt, ending at the divergence with the summary's final ζ... (song_huang
    # has no ζ: its final θ̂); a completed run's tail is empty.
    blown = client.simulate(preset="paper-mimo2-reversed", controller="song_huang",
                            overrides={"options.duration": 1.0})
    dt = blown.scenario["options"]["dt"]
    tail_t = blown.tail["t"][:, 0]
    check("diverged", blown.reason == "diverged", blown)
    check("tail length", 1 < len(tail_t) <= blown.header.divergence_tail_steps + 1
          and len(tail_t) == blown.summary.tail_samples, len(tail_t))
    check("tail shapes", all(blown.tail[s.name].shape == (len(tail_t), s.width)
                             for s in blown.header.signals))
    check("tail at dt over the last steps", np.allclose(np.diff(tail_t), dt, rtol=0, atol=1e-12)
          and tail_t[0] <= blown["t"][-1, 0] + dt, tail_t[:3])
    check("tail ends at the divergence", tail_t[-1] == blown.summary.end_time)
    check("tail's last state is the summary's",
          blown.tail["theta_hat"][-1, 0] == blown.metrics["final_theta_hat"],
          (blown.tail["theta_hat"][-1], blown.metrics.get("final_theta_hat")))
    check("no tail when completed", runs["pd"].tail["t"].shape == (0, 1))

    # run_controller: a PD law in Python gives the built-in PD's samples and metrics exactly.
    short = {"options.duration": 0.05}
    mine = client.run_controller(lambda obs: -400.0 * obs.e - 40.0 * obs.de,
                                 preset="paper-arm3", overrides=short, label="test_pd")
    built_in = client.simulate(preset="paper-arm3", overrides={
        **short, "controller": {"pd": {"kp": 400, "kd": 40}}})
    check("client law completed", mine.reason == "completed", mine)
    check("same samples", np.array_equal(mine["q"], built_in["q"])
          and np.array_equal(mine["u"], built_in["u"]))
    check("same metrics", mine.metrics == built_in.metrics,
          f"{mine.metrics} vs {built_in.metrics}")
    # The batched lockstep: a law of its own hold (u every 10th tick) that says so (Hold) gives
    # the samples of the same law answering every tick, from a tenth of the observations.
    def held_law(batched):
        held, seen = {}, [0]

        def law(obs):
            seen[0] += 1
            if obs.tick % 10 == 0:
                held["u"] = -400.0 * obs.e - 40.0 * obs.de
            return armbench.Hold(held["u"], 9) if batched else held["u"]
        return law, seen
    every_law, every_seen = held_law(False)
    batched_law, batched_seen = held_law(True)
    every = client.run_controller(every_law, preset="paper-arm3", overrides=short)
    batched = client.run_controller(batched_law, preset="paper-arm3", overrides=short)
    check("batched completed", batched.reason == "completed", batched)
    check("batched observations", (every_seen[0], batched_seen[0]) == (5000, 500),
          (every_seen[0], batched_seen[0]))
    check("batched same samples", all(np.array_equal(every[c], batched[c])
                                      for c in ("t", "q", "dq", "u", "e")))
    check("batched same metrics", every.metrics == batched.metrics,
          f"{every.metrics} vs {batched.metrics}")
    error = expect_error("wrong size", "INVALID_ARGUMENT", "u: must have 3 values",
                         lambda: client.run_controller(lambda obs: [0.0, 0.0],
                                                       preset="paper-arm3", overrides=short))
    check("summary says why", error.run.summary is not None
          and "u: must have 3 values" in error.run.summary.detail)
    expect_error("not finite", "INVALID_ARGUMENT", "u[0]: must be finite",
                 lambda: client.run_controller(lambda obs: [math.nan, 0.0, 0.0],
                                               preset="paper-arm3", overrides=short))

    def broken(obs):
        raise ZeroDivisionError("law failed")
    try:
        client.run_controller(broken, preset="paper-arm3", overrides=short)
        raise AssertionError("no exception from the law")
    except ZeroDivisionError:
        passed += 1
    client.close()

    # docs/python.md's example, shortened.
    out = subprocess.run([sys.executable, example, target, "0.5"], capture_output=True,
                         text=True, timeout=120)
    print(out.stdout, out.stderr)
    check("example", out.returncode == 0 and re.search(r"rms_e\s+\d", out.stdout)
          and "python_pd" in out.stdout and "proposed" in out.stdout, out.stderr)
finally:
    server.terminate()
    server.wait(timeout=30)
print(f"{passed} passed, 0 failed")
