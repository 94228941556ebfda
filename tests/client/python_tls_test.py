#!/usr/bin/env python3
"""The Python module (client/python/armbench) over mutual TLS against a real armbench-server on a
free loopback port, with certificates made here by the openssl CLI: with the client certificate
the run completes; without it, or in plaintext, the server refuses the client. armbench_study's
study() over the same mutual TLS (its channel and the CLI it calls)."""
import os
import subprocess
import sys
import tempfile

import armbench
from server_process import start_server

server_binary = sys.argv[1]
armbench_binary, source_dir = sys.argv[2], sys.argv[3]
from armbench import study as armbench_study  # noqa: E402


def make_certs(d):
    ec = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]

    def openssl(*args):
        subprocess.run(["openssl", *args], cwd=d, check=True, capture_output=True, timeout=60)

    openssl("req", "-x509", *ec, "-keyout", "ca.key", "-out", "ca.pem", "-days", "2",
            "-subj", "/CN=armbench-test-ca")
    for name, ext in (("server", "subjectAltName=IP:127.0.0.1,DNS:localhost\n"),
                      ("client", "extendedKeyUsage=clientAuth\n")):
        with open(os.path.join(d, f"{name}.ext"), "w") as f:
            f.write(ext)
        openssl("req", *ec, "-keyout", f"{name}.key", "-out", f"{name}.csr",
                "-subj", f"/CN=armbench-test-{name}")
        openssl("x509", "-req", "-in", f"{name}.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
                "-CAcreateserial", "-out", f"{name}.pem", "-days", "2", "-extfile", f"{name}.ext")


with tempfile.TemporaryDirectory(prefix="armbench-pytls-") as d:
    make_certs(d)
    path = lambda name: os.path.join(d, name)
    server, port = start_server(server_binary, "--workers", "1",
                                "--tls-cert", path("server.pem"), "--tls-key", path("server.key"),
                                "--tls-client-ca", path("ca.pem"))
    try:
        target = f"127.0.0.1:{port}"
        run_args = dict(preset="paper-arm3", controller="proposed_known",
                        overrides={"options.duration": 0.1})
        with armbench.Client(target, tls_ca=path("ca.pem"), tls_cert=path("client.pem"),
                             tls_key=path("client.key")) as client:
            run = client.simulate(**run_args)
        # paper-arm3: dt 1e-5, decimation 100 → 0.1 s gives 100 samples of 3 joints.
        assert run.reason == "completed", run.reason
        assert run.signals["q"].shape == (100, 3), run.signals["q"].shape

        # A study over the same mutual TLS: its Sweep calls and the CLI's plan and outputs.
        tls = dict(tls_ca=path("ca.pem"), tls_cert=path("client.pem"), tls_key=path("client.key"))
        with tempfile.TemporaryDirectory(prefix="armbench-pytls-study-") as out:
            summary = armbench_study.study(
                os.path.join(source_dir, "studies", "arm3-k-sweep.yaml"), out, target,
                sets=["base.options.duration=0.05", "axes.0.logspace.count=2"],
                armbench=armbench_binary, **tls)
            assert summary["runs"] == 6 and summary["finished"] == 6, summary
        try:
            armbench_study.study(os.path.join(source_dir, "studies", "arm3-k-sweep.yaml"),
                                 d, target, sets=["base.options.duration=0.05"],
                                 armbench=armbench_binary)
            raise AssertionError("a plaintext study was not refused")
        except subprocess.CalledProcessError:
            pass  # the CLI's plan already fails: the server refuses plaintext

        def refused(**tls):
            try:
                with armbench.Client(target, **tls) as client:
                    client.simulate(**run_args)
            except armbench.ArmbenchError as error:
                return error.code == "UNAVAILABLE"
            return False

        assert refused(tls_ca=path("ca.pem")), "no client certificate: not refused"
        assert refused(), "plaintext: not refused"
        try:
            armbench.Client(target, tls_cert=path("client.pem"))
            raise AssertionError("half a client certificate was accepted")
        except ValueError as error:
            assert "tls_key" in str(error), error
        try:
            armbench.Client(target, tls_ca=path("missing.pem"))
            raise AssertionError("a missing CA file was accepted")
        except OSError as error:
            assert "missing.pem" in str(error), error
    finally:
        server.terminate()
        server.wait(timeout=30)
print("8 passed, 0 failed")
