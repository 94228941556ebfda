#!/usr/bin/env python3
"""A Python client of armbench.v1: run one simulation on a remote armbench-server.

The stubs are generated from proto/armbench/v1/armbench.proto at build time
(build/proto/python); runtime needs Debian's python3-grpcio and python3-protobuf.

    PYTHONPATH=build/proto/python /usr/bin/python3 client/python/armbench_client.py \
        --server 127.0.0.1:50051 --preset paper-arm3 --controller proposed_known --duration 2

Against a server started with --tls-cert/--tls-key (and --tls-client-ca), add --tls-ca CA.pem
(and --tls-cert CLIENT.pem --tls-key CLIENT.key), as for the armbench CLI.
"""
import argparse
import math
import sys

import grpc
from armbench.v1 import armbench_pb2 as pb
from armbench.v1 import armbench_pb2_grpc as rpc


def channel_credentials(ca=None, cert=None, key=None):
    """TLS credentials for grpc.secure_channel: the server is verified against the CA in the
    PEM file `ca` (None: the system's roots); `cert` and `key` (PEM files, both or neither) are
    this client's certificate for a server that requires one (--tls-client-ca)."""
    if (cert is None) != (key is None):
        raise ValueError("a client certificate needs both --tls-cert and --tls-key")

    def read(path):
        with open(path, "rb") as f:
            return f.read()

    return grpc.ssl_channel_credentials(
        root_certificates=read(ca) if ca else None,
        private_key=read(key) if key else None,
        certificate_chain=read(cert) if cert else None)


def open_channel(server, ca=None, cert=None, key=None):
    """A channel to `server` ("host:port"): TLS when any of the TLS files is given, else
    plaintext."""
    if ca is None and cert is None and key is None:
        return grpc.insecure_channel(server)
    return grpc.secure_channel(server, channel_credentials(ca, cert, key))


def simulate(stub, request):
    """Streams one run. Returns (header, {signal: [values]}, summary); vector signals are
    row-major, so sample k of q is q[k*dof:(k+1)*dof]."""
    header, summary, columns = None, None, {}
    for response in stub.Simulate(request):
        kind = response.WhichOneof("kind")
        if kind == "header":
            header = response.header
            columns = {signal.name: [] for signal in header.signals}
        elif kind == "chunk":
            for column in response.chunk.columns:
                columns[column.name].extend(column.values)
        elif kind == "summary":
            summary = response.summary
    return header, columns, summary


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051")
    parser.add_argument("--preset", default="paper-arm3")
    parser.add_argument("--controller", default="proposed_known",
                        help="one of the server's controllers (its preset parameters)")
    parser.add_argument("--duration", type=float, default=2.0, help="[s]")
    parser.add_argument("--tls-ca", help="talk TLS, trusting this CA (PEM file)")
    parser.add_argument("--tls-cert", help="mutual TLS: this client's certificate (PEM file)")
    parser.add_argument("--tls-key", help="the private key of --tls-cert (PEM file)")
    args = parser.parse_args()

    request = pb.SimulateRequest(preset=args.preset)
    request.options.duration = args.duration
    # An empty parameter message selects the controller with the preset's parameters.
    getattr(request.controller, args.controller).SetInParent()
    try:
        channel = open_channel(args.server, args.tls_ca, args.tls_cert, args.tls_key)
    except (OSError, ValueError) as error:
        print(f"armbench: {error}", file=sys.stderr)
        return 2
    with channel:
        stub = rpc.ArmBenchStub(channel)
        try:
            header, columns, summary = simulate(stub, request)
        except grpc.RpcError as error:
            print(f"armbench: {error.code().name}: {error.details()}", file=sys.stderr)
            return 1
    dof = header.dof
    samples = len(columns["t"])
    e = columns["e"]
    last = [e[(samples - 1) * dof + i] for i in range(dof)]
    print(f"run {header.run_id}: {samples} samples of {dof} joints, "
          f"end {pb.EndReason.Name(summary.reason)}, wall {summary.wall_time_s:.3f} s")
    print(f"final |e| = {math.sqrt(sum(x * x for x in last)):.3g} rad")
    for name in sorted(summary.metrics):
        print(f"  {name:20s} {summary.metrics[name]:.6g}")
    return 0 if samples == summary.samples else 2


if __name__ == "__main__":
    sys.exit(main())
