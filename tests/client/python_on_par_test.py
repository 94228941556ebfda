#!/usr/bin/env python3
"""The Python package on par with the CLI, against a real armbench-server on a free loopback
port: save/load (.npz, .mat, .h5) round trips, to_dataframe against the CLI's trajectory.csv
columns, plot's panels in the palette's colours, the CLI's variant syntax in compare() and in
studies, unknown names as ArmbenchError with the known ones, a Python law's declared states
recorded like a built-in law's, and the observation's dt, tick and control period.

    python_on_par_test.py SERVER_BINARY ARMBENCH_BINARY SOURCE_DIR
"""
import csv
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import scipy.io
from google.protobuf import json_format

import armbench
from armbench.v1 import armbench_pb2 as pb
from server_process import start_server

server_binary, armbench_binary, source_dir = sys.argv[1], sys.argv[2], sys.argv[3]
passed = 0


def check(name, condition, detail=""):
    global passed
    assert condition, f"{name}: {detail}"
    passed += 1


def expect_error(name, code, texts, call):
    try:
        call()
    except armbench.ArmbenchError as error:
        check(f"{name}: code", error.code == code, error)
        for text in texts:
            check(f"{name}: says {text!r}", text in error.details, error.details)
        return error
    raise AssertionError(f"{name}: no ArmbenchError")


def same_mat(a, b):
    """Two values scipy.io.loadmat read (struct_as_record=False) hold the same: structs field
    for field, cells item for item, text as text, numbers exactly (NaN equal to NaN)."""
    if isinstance(a, scipy.io.matlab.mat_struct) or isinstance(b, scipy.io.matlab.mat_struct):
        return (type(a) is type(b) and sorted(a._fieldnames) == sorted(b._fieldnames) and
                all(same_mat(getattr(a, f), getattr(b, f)) for f in a._fieldnames))
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind == "U" or b.dtype.kind == "U":
        return "".join(a.ravel().tolist()) == "".join(b.ravel().tolist())
    if a.dtype == object or b.dtype == object:
        return a.shape == b.shape and all(same_mat(x, y) for x, y in zip(a.ravel(), b.ravel()))
    return a.shape == b.shape and np.array_equal(a.astype(np.float64), b.astype(np.float64),
                                                 equal_nan=True)


SHORT = {"options.duration": 0.05}
server, port = start_server(server_binary, "--workers", "2")
try:
    client = armbench.Client(f"127.0.0.1:{port}")
    run = client.simulate(preset="paper-arm3", overrides=SHORT)
    diverged = client.simulate(preset="paper-arm3", controller="song_huang",
                               overrides={"faults.polarity": "negative", "options.duration": 1})
    check("a run that diverges, with its full-rate tail", diverged.reason == "diverged" and
          len(diverged.tail["t"]) > 1, diverged)

    with tempfile.TemporaryDirectory() as tmp:
        # save / load: every format gives back the same run, a diverged one's tail included.
        for suffix in (".npz", ".mat", ".h5"):
            for what, saved in (("run", run), ("diverged", diverged)):
                path = os.path.join(tmp, what + suffix)
                saved.save(path)
                back = armbench.load(path)
                check(f"{what}{suffix}: header", back.header == saved.header)
                check(f"{what}{suffix}: summary", back.summary == saved.summary)
                for arrays, saved_arrays in ((back.signals, saved.signals),
                                             (back.tail, saved.tail)):
                    check(f"{what}{suffix}: signals and tail",
                          list(arrays) == list(saved_arrays) and all(
                              np.array_equal(arrays[k], saved_arrays[k], equal_nan=True) and
                              arrays[k].shape == saved_arrays[k].shape for k in saved_arrays))
                check(f"{what}{suffix}: metrics", back.metrics == saved.metrics)
        try:
            run.save(os.path.join(tmp, "run.xlsx"))
            raise AssertionError("save accepted .xlsx")
        except ValueError as error:
            check("an unknown suffix names the known ones", ".npz" in str(error) and
                  ".mat" in str(error) and ".h5" in str(error), error)

        # to_dataframe has trajectory.csv's columns and values (the CLI's file, same run).
        out = os.path.join(tmp, "cli")
        subprocess.run([armbench_binary, "--server", f"127.0.0.1:{port}", "run", "--preset",
                        "paper-arm3", "--set", "options.duration=0.05", "--no-plots",
                        "--no-progress", "--export", "mat", "--out", out], check=True,
                       capture_output=True, timeout=120)
        # run.save's .mat holds the CLI's trajectory.mat of the same run, variable for variable.
        cli_mat = scipy.io.loadmat(os.path.join(out, "trajectory.mat"), struct_as_record=False)
        mine_mat = scipy.io.loadmat(os.path.join(tmp, "run.mat"), struct_as_record=False)
        cli_names = {k for k in cli_mat if not k.startswith("__")}
        # Two runs: their headers differ in run id and provenance (their messages are compared
        # below through load()), their labels ("" here: simulate names no controller).
        own = {"armbench_header", "armbench_summary", "armbench_label"}
        for name in sorted(cli_names - own):
            check(f".mat as the CLI's: {name}", name in mine_mat and
                  same_mat(cli_mat[name], mine_mat[name]), name)
        check(".mat: the same variables", {k for k in mine_mat if not k.startswith("__")} ==
              cli_names, cli_names ^ set(mine_mat))
        # armbench.load reads the CLI's file as a Run.
        cli_run = armbench.load(os.path.join(out, "trajectory.mat"))
        check("load(CLI's .mat): label and stream", (cli_run.label, cli_run.stream) ==
              ("proposed", "complete"), (cli_run.label, cli_run.stream))
        check("load(CLI's .mat): the signals' declarations",
              list(cli_run.header.signals) == list(run.header.signals))
        check("load(CLI's .mat): the samples", all(
            np.array_equal(cli_run[k], run[k]) for k in run.signals))
        check("load(CLI's .mat): the metrics", cli_run.metrics == run.metrics)
        check("load(CLI's .mat): the scenario", cli_run.scenario == run.scenario)
        with open(os.path.join(out, "trajectory.csv"), newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
        frame = run.to_dataframe()
        check("to_dataframe: the CSV's columns", list(frame.columns) == rows[0],
              (list(frame.columns), rows[0]))
        csv_values = np.array([[float(x) for x in row] for row in rows[1:]])
        check("to_dataframe: the CSV's values (the same deterministic run)",
              np.array_equal(frame.to_numpy(), csv_values))

    # plot: the CLI's figures, each law in the palette's colour.
    runs = client.compare(["proposed", "proposed:k=50", "pd"], preset="paper-arm3",
                          overrides=SHORT)
    figures = armbench.plot(runs)
    check("plot: the CLI's figures", {"joint_positions", "tracking_error", "control_input",
                                      "actuator_output", "error_norm", "adaptive_states",
                                      "s"} <= set(figures), sorted(figures))
    check("plot: a panel per joint", len(figures["tracking_error"].axes) == 3)
    with open(os.path.join(os.path.dirname(armbench.__file__), "palette.json"),
              encoding="utf-8") as f:
        palette = json.load(f)
    check("palette: every law of the proto has a style",
          set(armbench.requests.controller_names()) <= set(palette["laws"]))
    # The palette as the source states it (sim/palette.cc).
    with open(os.path.join(source_dir, "sim", "palette.cc"), encoding="utf-8") as f:
        source = f.read()
    for law, style in palette["laws"].items():
        check(f"palette: {law} as palette.cc", f'{{"{law}", "{style["color"]}", '
                                               f'"{style["dash"]}"}}' in source, law)
    from matplotlib.colors import to_hex
    lines = figures["tracking_error"].axes[0].get_lines()
    colours = {line.get_label(): to_hex(line.get_color()) for line in lines}
    check("plot: proposed in its colour", colours["proposed"] == palette["laws"]["proposed"]["color"])
    check("plot: pd in its colour", colours["pd"] == palette["laws"]["pd"]["color"])
    check("plot: a variant in its law's colour",
          colours["proposed:k=50"] == palette["laws"]["proposed"]["color"])
    styles = {line.get_label(): line.get_linestyle() for line in lines}
    check("plot: a variant in another dash", styles["proposed:k=50"] != styles["proposed"])

    one = armbench.plot(run, window=(0.01, 0.02))
    times = one["tracking_error"].axes[0].get_lines()[0].get_xdata()
    check("plot: a Run alone, its window", len(times) > 0 and times.min() >= 0.01 and
          times.max() <= 0.02, (times.min(), times.max()))
    check("plot: a law without states has no state figure", "adaptive_states" not in
          armbench.plot(runs["pd"]))

    # The CLI's variant syntax: labels as the CLI's, the parameter applied to that run alone.
    check("compare: labels", list(runs) == ["proposed", "proposed:k=50", "pd"], list(runs))
    check("compare: the variant's k", runs["proposed:k=50"].scenario["controller"]["proposed"]["k"]
          == 50)
    check("compare: the default k stays", runs["proposed"].scenario["controller"]["proposed"]["k"]
          != 50)
    check("compare: the variant differs", not np.array_equal(runs["proposed"]["u"],
                                                             runs["proposed:k=50"]["u"]))
    # The same entry means the same law to both clients, enum suffixes included.
    entry = "proposed:nussbaum.kind=zeta2_sin:k=50"
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([armbench_binary, "--server", f"127.0.0.1:{port}", "compare", "--preset",
                        "paper-arm3", "--controllers", entry, "--set", "options.duration=0.01",
                        "--no-plots", "--no-progress", "--out", tmp], check=True,
                       capture_output=True, timeout=120)
        with open(os.path.join(tmp, "summary.json"), encoding="utf-8") as f:
            cli = json.load(f)["runs"][entry]["scenario"]["controller"]
    mine = client.compare([entry], preset="paper-arm3", overrides={"options.duration": 0.01},
                          summary_only=True)[entry]
    check("compare: the CLI's variant, field for field",
          mine.header.scenario.controller == json_format.ParseDict(cli, pb.Controller()),
          (mine.header.scenario.controller, cli))
    twice = client.compare(["pd", "pd"], preset="paper-arm3", overrides=SHORT,
                           summary_only=True)
    check("compare: a repeated entry is numbered", list(twice) == ["pd", "pd#2"], list(twice))

    # Unknown names: ArmbenchError with the known ones, before anything is sent.
    known = ", ".join(armbench.requests.controller_names())
    expect_error("simulate: unknown controller", "INVALID_ARGUMENT",
                 ["unknown controller 'songhuang'", f"(known: {known})"],
                 lambda: client.simulate(preset="paper-arm3", controller="songhuang"))
    expect_error("compare: unknown controller", "INVALID_ARGUMENT",
                 ["unknown controller 'songhuang'", "song_huang"],
                 lambda: client.compare(["proposed", "songhuang:k=5"], preset="paper-arm3"))
    expect_error("compare: unknown parameter", "INVALID_ARGUMENT",
                 ["proposed:kk=5", "kk"],
                 lambda: client.compare(["proposed:kk=5"], preset="paper-arm3"))
    expect_error("compare: not PARAM=VALUE", "INVALID_ARGUMENT",
                 ["expected proposed:PARAM=VALUE, got 'k'"],
                 lambda: client.compare(["proposed:k"], preset="paper-arm3"))

    # A Python law's states, recorded like a built-in law's; the observation's periods.
    period = 1e-3
    seen, returned = [], {}

    def law(obs):
        seen.append((obs.tick, obs.t, obs.dt, obs.control_period))
        zeta = 0.5 * obs.tick  # a state the law integrates
        s = 20.0 * obs.e + obs.de
        returned[obs.tick] = (obs.t, zeta, s)
        return -400 * obs.e - 40 * obs.de, {"zeta": zeta, "s": s}

    states = [armbench.State("zeta", adaptive=True, doc="a counter"),
              armbench.State("s", per_joint=True, unit=(1, 0, -1), doc="filtered error")]
    mine = client.run_controller(law, preset="paper-arm3", states=states,
                                 overrides={"options.duration": 0.02,
                                            "options.control_period": period,
                                            "options.decimation": 10})
    dt = mine.scenario["options"]["dt"]
    check("observation: tick counts from 0", [s[0] for s in seen] == list(range(len(seen))))
    check("observation: dt is the run's", all(s[2] == dt for s in seen), (seen[0], dt))
    check("observation: control_period is the run's", all(s[3] == period for s in seen))
    check("observation: t advances by the control period",
          np.allclose(np.diff([s[1] for s in seen]), period))
    header = {s.name: s for s in mine.header.signals}
    check("states: in the header as the controller's", header["zeta"].source ==
          pb.SIGNAL_SOURCE_CONTROLLER and header["s"].width == 3)
    check("states: s's unit", header["s"].unit == "rad/s", header["s"].unit)
    # Each sample holds the value the law returned at the last tick at or before it.
    ticks = sorted(returned)
    times = np.array([returned[k][0] for k in ticks])
    for i, t in enumerate(mine["t"][:, 0]):
        k = ticks[int(np.searchsorted(times, t + 1e-12, side="right")) - 1]
        assert mine["zeta"][i, 0] == returned[k][1], (t, mine["zeta"][i, 0], returned[k][1])
        assert np.array_equal(mine["s"][i], returned[k][2]), t
    check("states: every sample holds the law's values", len(mine["t"]) > 1)
    zetas = [returned[k][1] for k in ticks if returned[k][0] < 0.02]
    check("states: max_zeta over the control updates", mine.metrics["max_zeta"] == max(zetas),
          (mine.metrics.get("max_zeta"), max(zetas)))
    check("states: final_zeta at the last update", mine.metrics["final_zeta"] == zetas[-1],
          (mine.metrics.get("final_zeta"), zetas[-1]))
    expect_error("states: a loop signal's name", "INVALID_ARGUMENT",
                 ["states[0].name", "'q' is a signal of the loop"],
                 lambda: client.run_controller(lambda obs: (0 * obs.q, [0]), preset="paper-arm3",
                                               states=[armbench.State("q")], overrides=SHORT))
    try:
        client.run_controller(lambda obs: (0 * obs.q, {"zeta": 1.0}), preset="paper-arm3",
                              states=[armbench.State("zeta"), armbench.State("theta")],
                              overrides=SHORT)
        raise AssertionError("a missing state value was accepted")
    except ValueError as error:
        check("states: a missing value is named", "no value for theta" in str(error), error)

    # docs/python.md's law with states, as written there, over a shortened run.
    with open(os.path.join(source_dir, "docs", "python.md"), encoding="utf-8") as f:
        doc = f.read()
    section = doc[doc.index("## A law in Python"):]
    example = section[section.index("```python\n") + 10:section.index("\n```", section.index(
        "```python"))]
    example = example.replace('overrides={"options.control_period": 1e-3}',
                              'overrides={"options.control_period": 1e-3, '
                              '"options.duration": 0.05}')
    check("docs: the example is shortened here", '"options.duration": 0.05' in example)
    scope = {"armbench": armbench, "client": client}
    exec(example, scope)  # noqa: S102 — the documentation's own code
    documented = scope["run"]
    check("docs: the example completes", documented.reason == "completed", documented)
    check("docs: its adaptive state has its metric", documented.metrics["max_theta_hat"] ==
          documented["theta_hat"].max() and documented["theta_hat"][-1, 0] > 0)

    # Studies accept the variant syntax too.
    with tempfile.TemporaryDirectory() as tmp:
        summary = armbench.study.study(
            os.path.join(source_dir, "studies", "arm3-k-sweep.yaml"), os.path.join(tmp, "k"),
            f"127.0.0.1:{port}", armbench=armbench_binary,
            sets=["base.options.duration=0.05", "axes.0.logspace.count=1"],
            variants=["proposed", "proposed:lambda1=10"])
        check("study: the variants' labels", set(summary["variants"]) ==
              {"proposed", "proposed:lambda1=10"}, list(summary["variants"]))
        with open(os.path.join(tmp, "k", "results.csv"), newline="", encoding="utf-8") as f:
            check("study: a row per variant", sorted(r["variant"] for r in csv.DictReader(f)) ==
                  ["proposed", "proposed:lambda1=10"])
    client.close()
finally:
    server.terminate()
    server.wait(timeout=30)

print(f"python on par: {passed} checks passed")
