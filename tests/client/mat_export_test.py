#!/usr/bin/env python3
"""`armbench run --export mat` and `armbench compare --export mat`: trajectory.mat beside each
trajectory.csv, read back with scipy.io.loadmat and compared with the CSV (every signal, value
for value), summary.json (the metrics, the scenario) and the run's own header (units); an
unknown --export format is refused naming the known one.

    mat_export_test.py ARMBENCH_BINARY
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
import scipy.io

armbench = sys.argv[1]
passed = 0


def check(name, condition, detail=""):
    global passed
    assert condition, f"{name}: {detail}"
    passed += 1


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(x) for x in row] for row in rows[1:]])


def compare_with_csv(directory, what, csv_name="trajectory.csv", variables=None):
    """Every signal of `directory`/trajectory.mat (or of the struct `variables` in it) against
    the CSV's columns; returns the file and the signals' names."""
    mat = scipy.io.loadmat(os.path.join(directory, "trajectory.mat"), squeeze_me=False,
                           struct_as_record=False)
    columns, values = read_csv(os.path.join(directory, csv_name))
    if variables is None:
        source = mat
    else:
        struct = mat[variables][0, 0]
        source = {field: getattr(struct, field) for field in struct._fieldnames}
    # The CSV's columns: scalar signals by name, per-joint ones name1..namem, in header order.
    at = 0
    signals = []
    while at < len(columns):
        name = columns[at]
        if name in source:
            width = 1
        else:
            name = name.rstrip("0123456789")
            width = sum(1 for c in columns[at:] if c.rstrip("0123456789") == name
                        and c[len(name):].isdigit())
        check(f"{what}: {name} is a variable", name in source, sorted(source))
        variable = source[name]
        check(f"{what}: {name} is samples × width", variable.shape == (len(values), width),
              variable.shape)
        # The CSV writes the shortest text that reads back to the same double: equal exactly.
        check(f"{what}: {name} equals the CSV", np.array_equal(variable, values[:, at:at + width],
                                                               equal_nan=True))
        signals.append(name)
        at += width
    return mat, signals


with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "run")
    result = subprocess.run([armbench, "run", "--preset", "paper-arm3", "--set",
                             "options.duration=0.2", "--export", "mat", "--no-plots",
                             "--no-progress", "--out", out], capture_output=True, text=True,
                            timeout=120)
    check("run --export mat exits 0", result.returncode == 0, result.stderr)
    check("it says it wrote trajectory.mat", "trajectory.mat" in result.stdout, result.stdout)
    mat, signals = compare_with_csv(out, "run")
    check("every loop signal and the law's", {"t", "q", "e", "u", "u_a", "zeta"} <= set(signals),
          signals)
    with open(os.path.join(out, "summary.json"), encoding="utf-8") as f:
        summary = json.load(f)
    metrics = mat["metrics"][0, 0]
    for name, value in summary["metrics"].items():
        got = float(getattr(metrics, name)[0, 0])
        check(f"metric {name}", (value is None and math.isnan(got)) or got == value,
              f"{got} vs {value}")
    scenario = mat["scenario"][0, 0]
    options = scenario.options[0, 0]
    expected = summary["scenario"]["options"]
    check("scenario.preset", str(scenario.preset[0]) == summary["scenario"]["preset"])
    for field in ("dt", "duration", "decimation"):
        check(f"scenario.options.{field}", float(getattr(options, field)[0, 0]) ==
              float(expected[field]), f"{getattr(options, field)} vs {expected[field]}")
    actuators = scenario.faults[0, 0].actuators
    check("repeated messages are cell arrays of structs",
          actuators.dtype == object and actuators.shape == (1, len(
              summary["scenario"]["faults"]["actuators"])), actuators.shape)
    tail = mat["divergence_tail"][0, 0]
    check("a run that did not diverge: a tail of 0 rows", tail.q.shape == (0, 3) and
          tail.t.shape == (0, 1), (tail.q.shape, tail.t.shape))
    units = mat["units"][0, 0]
    check("units: q in rad", str(units.q[0]) == "rad", units.q)
    check("units: u in N·m (UTF-8)", str(units.u[0]) == "N·m", units.u)
    with open(os.path.join(out, "manifest.json"), encoding="utf-8") as f:
        check("the manifest lists it", "trajectory.mat" in f.read())

    # A diverged run: its full-rate tail as divergence_tail.csv holds it.
    out = os.path.join(tmp, "diverged")
    result = subprocess.run([armbench, "run", "--preset", "paper-arm3", "--controller",
                             "song_huang", "--set", "faults.polarity=negative", "--set",
                             "options.duration=1", "--export", "mat", "--no-plots",
                             "--no-progress", "--out", out], capture_output=True, text=True,
                            timeout=120)
    check("a diverged run exits 9", result.returncode == 9, result.stderr)
    compare_with_csv(out, "diverged run")
    _, tail_signals = compare_with_csv(out, "divergence tail", "divergence_tail.csv",
                                       "divergence_tail")
    check("the tail has every signal", "theta_hat" in tail_signals, tail_signals)

    # compare: one beside each run's CSV.
    out = os.path.join(tmp, "compare")
    result = subprocess.run([armbench, "compare", "--preset", "paper-arm3", "--controllers",
                             "proposed,pd", "--set", "options.duration=0.1", "--export", "mat",
                             "--no-plots", "--no-progress", "--out", out], capture_output=True,
                            text=True, timeout=120)
    check("compare --export mat exits 0", result.returncode == 0, result.stderr)
    _, proposed = compare_with_csv(os.path.join(out, "proposed"), "compare proposed")
    _, pd = compare_with_csv(os.path.join(out, "pd"), "compare pd")
    check("each run has its own law's signals", "zeta" in proposed and "zeta" not in pd,
          (proposed, pd))

    result = subprocess.run([armbench, "run", "--preset", "paper-arm3", "--export", "xls",
                             "--out", os.path.join(tmp, "bad")], capture_output=True, text=True,
                            timeout=60)
    check("an unknown format is refused", result.returncode != 0 and
          "--export: unknown format 'xls' (known: mat)" in result.stderr, result.stderr)

print(f"mat export: {passed} checks passed")
