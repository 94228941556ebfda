#!/usr/bin/env python3
"""The Python module's results-store calls (client.runs, client.runs_frame, client.run) against
a real armbench-server keeping its runs in a temporary store (--store, --store-samples)."""
import os
import sys
import tempfile

import numpy as np

import armbench
from server_process import start_server

server_binary = sys.argv[1]
passed = 0


def check(name, condition, detail=""):
    global passed
    assert condition, f"{name}: {detail}"
    passed += 1


with tempfile.TemporaryDirectory() as tmp:
    store = os.path.join(tmp, "results.db")
    server, port = start_server(server_binary, "--workers", "2", "--store", store,
                                "--store-samples")
    try:
        client = armbench.Client(f"127.0.0.1:{port}")
        run = client.simulate(preset="paper-arm3", controller="proposed",
                              overrides={"options.duration": 0.3},
                              tags={"branch": "main", "commit": "abc1234"})
        runs = client.compare(["proposed_known", "song_huang"], preset="paper-arm3",
                              overrides={"options.duration": 0.3}, summary_only=True,
                              tags={"branch": "topic"})
        check("stored id", run.header.stored_run_id.endswith(run.run_id),
              run.header.stored_run_id)
        check("provenance", run.header.provenance.git_commit != ""
              and len(run.header.provenance.request_hash) == 64, run.header.provenance)

        listed = client.runs()
        check("every run, newest first", [r["label"] for r in listed][-1] == "proposed"
              and len(listed) == 3, [r["label"] for r in listed])
        main = client.runs(tags={"branch": "main"})
        check("by tag", len(main) == 1 and main[0]["run_id"] == run.header.stored_run_id, main)
        check("commit from the tag", main[0]["commit"] == "abc1234", main[0])
        check("metrics", main[0]["metrics"]["rms_e"] == run.metrics["rms_e"], main[0]["metrics"])
        check("by controller", [r["label"] for r in client.runs(controller="song_huang")]
              == ["song_huang"])
        check("by commit", len(client.runs(commit="abc1234")) == 1)
        check("limit", len(client.runs(limit=2)) == 2)

        again = client.run(run.header.stored_run_id)
        check("a stored run is a Run", again.reason == "completed" and again.metrics == run.metrics,
              again)
        check("its samples", all(np.array_equal(again[s], run[s]) for s in run.signals),
              list(run.signals))
        check("its entry", again.entry.tags["branch"] == "main")
        summary_only = client.run(client.runs(controller="song_huang")[0]["run_id"])
        check("no samples of a summary-only run", len(summary_only["t"]) == 0)

        try:
            client.run("no-such-run")
            raise AssertionError("no error for an unknown run")
        except armbench.ArmbenchError as error:
            check("unknown run", error.code == "NOT_FOUND" and "no-such-run" in error.details,
                  error)
        try:
            import pandas  # noqa: F401
            frame = client.runs_frame(tags={"branch": "topic"})
            check("frame", len(frame) == 2 and "rms_e" in frame.columns, frame)
        except ImportError:
            try:
                client.runs_frame()
                raise AssertionError("runs_frame without pandas")
            except ImportError as error:
                check("frame needs pandas", "python3-pandas" in str(error), error)
    finally:
        server.terminate()
        server.wait(timeout=30)

print(f"python store test: {passed} checks passed")
