"""Studies from Python: grids and Monte Carlo over one armbench-server or many replicas.

    from armbench.study import study, sweep, sweep_call, open_channel
    summary = study("studies/arm3-k-sweep.yaml", "out/k",
                    server="127.0.0.1:50051,127.0.0.1:50052",      # or one DNS name
                    sets=["base.options.duration=2"],               # --set on the study file
                    variants=["proposed", "proposed:lambda1=10"])   # the CLI's variant syntax
    summary["variants"]["proposed"]["metrics"]["rms_e"]["median"]

`study` lets the `armbench` CLI expand the study file (`armbench study --plan`: the same points,
random draws and keys as the CLI), runs the points itself over a round_robin channel, appending
each result to OUT/results.jsonl as it arrives (so a rerun resumes), and lets the CLI write
results.csv, summary.json and the figures. `sweep` runs a list of SweepRuns, one small Sweep call
each, spread over the replicas by gRPC's round_robin and retried on another replica when one
fails; `sweep_call` is one Sweep call on one server (a whole study in one call).

Runtime: Debian's python3-grpcio and python3-protobuf (the armbench package: docs/python.md).
"""
import concurrent.futures
import ipaddress
import json
import os
import subprocess
import time

import grpc
from google.protobuf import json_format
from armbench.v1 import armbench_pb2 as pb
from armbench.v1 import armbench_pb2_grpc as rpc
from armbench import stream_check
from armbench.client import channel_credentials
from armbench.requests import parse_variants

ROUND_ROBIN = json.dumps({"loadBalancingConfig": [{"round_robin": {}}]})

RETRYABLE = {
    grpc.StatusCode.UNAVAILABLE,         # the replica died or is shutting down
    grpc.StatusCode.RESOURCE_EXHAUSTED,  # busy now (only "server busy"; a limit is final)
    grpc.StatusCode.CANCELLED,           # cancelled by the server
    grpc.StatusCode.DEADLINE_EXCEEDED,
    grpc.StatusCode.ABORTED,
    grpc.StatusCode.INTERNAL,
    grpc.StatusCode.UNKNOWN,
}


def channel_target(servers):
    """The gRPC target of "host:port" (as is: a DNS name may resolve to many replicas) or of a
    comma-separated list of IP addresses ("ipv4:a:p1,b:p2"), as the CLI's --server."""
    entries = [s.strip() for s in servers.split(",") if s.strip()]
    if not entries:
        raise ValueError("no server address given")
    if len(entries) == 1:
        return entries[0]
    hosts = [e.rsplit(":", 1)[0].strip("[]") for e in entries]
    versions = set()
    for host in hosts:
        try:
            versions.add(ipaddress.ip_address(host).version)
        except ValueError:
            raise ValueError(f"a list of replicas must be IP addresses (got {host!r}); for host "
                             "names give one DNS name that resolves to every replica") from None
    if len(versions) != 1:
        raise ValueError("a list of replicas must be of one address family")
    return ("ipv4:" if versions == {4} else "ipv6:") + ",".join(entries)


def open_channel(servers, tls_ca=None, tls_cert=None, tls_key=None):
    """A channel whose calls go round_robin over the servers' addresses: plaintext, or TLS when
    any of `tls_ca`, `tls_cert`, `tls_key` is given (armbench.client.channel_credentials, as the
    CLI's --tls-ca/--tls-cert/--tls-key)."""
    options = [
        ("grpc.service_config", ROUND_ROBIN),
        ("grpc.keepalive_time_ms", 10000),
        ("grpc.keepalive_timeout_ms", 5000),
        ("grpc.max_receive_message_length", 64 << 20),
    ]
    if tls_ca is None and tls_cert is None and tls_key is None:
        return grpc.insecure_channel(channel_target(servers), options=options)
    return grpc.secure_channel(channel_target(servers),
                               channel_credentials(tls_ca, tls_cert, tls_key), options=options)


def sweep_call(stub, runs):
    """One Sweep call: yields a SweepResponse per run as each finishes."""
    yield from stub.Sweep(pb.SweepRequest(runs=list(runs)))


def _retryable(error):
    if error.code() == grpc.StatusCode.RESOURCE_EXHAUSTED:
        return (error.details() or "").startswith("server busy")
    return error.code() in RETRYABLE


def sweep(channel, runs, concurrency=4, attempts=8):
    """Runs SweepRuns, one Sweep call each, `concurrency` in flight on `channel` (open_channel:
    round_robin over the replicas). Yields each SweepResponse as it finishes (completion order;
    each names its point and variant). A call that fails is retried, on the next replica, up to
    `attempts` times; a run whose summary says cancelled (its server shut down) is retried too."""
    stub = rpc.ArmBenchStub(channel)

    def one(run):
        last = None
        for attempt in range(1, attempts + 1):
            try:
                result = None
                answered = {(run.point, run.variant): False}
                for response in sweep_call(stub, [run]):
                    # Checked before it is recorded, as the CLI checks it (a violation is not
                    # retried: the server would send it again).
                    if stream_check.sweep_result(response, answered):
                        result = response
                if result is not None:
                    return result
                last = "cancelled by the server"
            except grpc.RpcError as error:
                if not _retryable(error):
                    raise
                last = f"{error.code().name}: {error.details()}"
            time.sleep(min(0.1 * 2 ** (attempt - 1), 5.0))
        raise RuntimeError(f"point {run.point} ({run.variant}) failed {attempts} times; last: {last}")

    with concurrent.futures.ThreadPoolExecutor(max_workers=concurrency) as pool:
        futures = [pool.submit(one, run) for run in runs]
        try:
            for future in concurrent.futures.as_completed(futures):
                yield future.result()
        finally:
            for future in futures:
                future.cancel()


def _read_jsonl(path, message_type):
    out = []
    if not os.path.exists(path):
        return out
    with open(path, encoding="utf-8") as lines:
        for line in lines:
            line = line.strip()
            if not line:
                continue
            try:
                out.append(json_format.Parse(line, message_type()))
            except json_format.ParseError:
                pass  # a line cut off by a crash: its run is run again
    return out


def variant_sets(variants):
    """The study-file override that replaces its variants with the CLI's `--controllers`
    entries ("proposed", "proposed:k=50"), each labelled by itself as compare labels it."""
    listed = []
    for label, controller in parse_variants(variants):
        tree = json_format.MessageToDict(controller, preserving_proto_field_name=True)
        listed.append({"label": label, "controller": tree})
    return [f"variants={json.dumps(listed)}"]


def study(spec, out_dir, server, sets=(), armbench="armbench", concurrency=None,
          tls_ca=None, tls_cert=None, tls_key=None, variants=None):
    """Runs the study file `spec` into `out_dir` over `server` (see the module doc). Returns
    summary.json as a dict. Resumes: runs already in out_dir/results.jsonl are not run again.
    `concurrency`: Sweep calls in flight, by default 4 per server (the CLI's --parallel rule).
    `tls_*`: as open_channel, passed to the CLI as its --tls-* flags too. `variants`: the laws
    to run instead of the file's, in the CLI's variant syntax (["proposed", "proposed:k=50"]),
    applied after `sets`."""
    sets = list(sets) + (variant_sets(variants) if variants is not None else [])
    set_args = [arg for s in sets for arg in ("--set", s)]
    tls_args = [arg for flag, path in (("--tls-ca", tls_ca), ("--tls-cert", tls_cert),
                                       ("--tls-key", tls_key)) if path for arg in (flag, path)]
    cli = [armbench, "--server", server, *tls_args, "study", spec, "--out", out_dir, *set_args]
    subprocess.run(cli + ["--plan"], check=True, stdout=subprocess.DEVNULL)
    plan = _read_jsonl(os.path.join(out_dir, "plan.jsonl"), pb.SweepRun)
    results_path = os.path.join(out_dir, "results.jsonl")
    done = {r.key for r in _read_jsonl(results_path, pb.SweepResponse)}
    todo = [run for run in plan if run.key not in done]
    if concurrency is None:
        concurrency = 4 * len([s for s in server.split(",") if s.strip()])
    with open_channel(server, tls_ca, tls_cert, tls_key) as channel, open(results_path, "a", encoding="utf-8") as out:
        for response in sweep(channel, todo, concurrency=concurrency):
            out.write(json_format.MessageToJson(response, indent=None,
                                                preserving_proto_field_name=True) + "\n")
            out.flush()
    subprocess.run(cli + ["--no-progress"], check=True, stdout=subprocess.DEVNULL)
    with open(os.path.join(out_dir, "summary.json"), encoding="utf-8") as summary:
        return json.load(summary)
