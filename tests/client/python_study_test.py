#!/usr/bin/env python3
"""armbench_study against two real armbench-server replicas on free loopback ports: a shipped
study (shortened) through study(), the same runs in one Sweep call on one replica, identical."""
import csv
import os
import sys
import tempfile

server_binary, armbench_binary, source_dir = sys.argv[1], sys.argv[2], sys.argv[3]
from armbench import study as armbench_study  # noqa: E402
from armbench.v1 import armbench_pb2_grpc as rpc  # noqa: E402
from server_process import start_server  # noqa: E402


replicas = [start_server(server_binary, "--workers", "1") for _ in range(2)]
try:
    servers = ",".join(f"127.0.0.1:{port}" for _, port in replicas)
    assert armbench_study.channel_target(servers).startswith("ipv4:127.0.0.1:")
    with tempfile.TemporaryDirectory() as out:
        summary = armbench_study.study(
            os.path.join(source_dir, "studies", "arm3-k-sweep.yaml"), out, servers,
            sets=["base.options.duration=0.3", "axes.0.logspace.count=2"],
            armbench=armbench_binary)
        assert summary["runs"] == 6 and summary["finished"] == 6, summary
        for label in ("proposed", "proposed_known", "song_huang"):
            assert summary["variants"][label]["completed"] == 2, summary["variants"][label]
        with open(os.path.join(out, "results.csv"), encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        assert [r["k"] for r in rows] == ["10"] * 3 + ["1000"] * 3, rows
        # A rerun finds everything done.
        again = armbench_study.study(
            os.path.join(source_dir, "studies", "arm3-k-sweep.yaml"), out, servers,
            sets=["base.options.duration=0.3", "axes.0.logspace.count=2"],
            armbench=armbench_binary)
        assert again["finished"] == 6
        with open(os.path.join(out, "results.jsonl"), encoding="utf-8") as f:
            assert len(f.readlines()) == 6

        # The whole plan in one Sweep call on one replica: the same metrics, bit for bit.
        plan = armbench_study._read_jsonl(os.path.join(out, "plan.jsonl"),
                                          armbench_study.pb.SweepRun)
        results = {r.key: r for r in armbench_study._read_jsonl(
            os.path.join(out, "results.jsonl"), armbench_study.pb.SweepResponse)}
        with armbench_study.open_channel(f"127.0.0.1:{replicas[0][1]}") as channel:
            one_call = list(armbench_study.sweep_call(rpc.ArmBenchStub(channel), plan))
        assert len(one_call) == 6
        for r in one_call:
            assert dict(r.summary.metrics) == dict(results[r.key].summary.metrics), r.key
finally:
    for server, _ in replicas:
        server.terminate()
        server.wait(timeout=30)
print("1 passed, 0 failed")
