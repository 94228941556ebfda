#!/usr/bin/env python3
"""Runs the Python client over mutual TLS against a real armbench-server on a free loopback
port, with certificates made here by the openssl CLI: with the client certificate the run
completes; without it, or in plaintext, the server refuses the client."""
import os
import re
import subprocess
import sys
import tempfile

server_binary, client_script = sys.argv[1], sys.argv[2]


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
    server = subprocess.Popen([server_binary, "--listen", "127.0.0.1:0", "--workers", "1",
                               "--tls-cert", path("server.pem"), "--tls-key", path("server.key"),
                               "--tls-client-ca", path("ca.pem")],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        port = None
        for line in server.stdout:
            match = re.search(r"\(port (\d+)\)", line)
            if match:
                port = match.group(1)
                break
        assert port, "the server did not say which port it listens on"
        common = [sys.executable, client_script, "--server", f"127.0.0.1:{port}",
                  "--preset", "paper-arm3", "--controller", "proposed_known", "--duration", "0.1"]
        ok = subprocess.run(common + ["--tls-ca", path("ca.pem"), "--tls-cert", path("client.pem"),
                                      "--tls-key", path("client.key")],
                            capture_output=True, text=True, timeout=120)
        print(ok.stdout, ok.stderr)
        assert ok.returncode == 0, f"client exit {ok.returncode}"
        # paper-arm3: dt 1e-5, decimation 100 → 0.1 s gives 100 samples of 3 joints.
        assert "100 samples of 3 joints, end END_REASON_COMPLETED" in ok.stdout, ok.stdout

        no_cert = subprocess.run(common + ["--tls-ca", path("ca.pem")],
                                 capture_output=True, text=True, timeout=120)
        assert no_cert.returncode == 1 and "UNAVAILABLE" in no_cert.stderr, no_cert.stderr

        plaintext = subprocess.run(common, capture_output=True, text=True, timeout=120)
        assert plaintext.returncode == 1 and "UNAVAILABLE" in plaintext.stderr, plaintext.stderr

        half = subprocess.run(common + ["--tls-cert", path("client.pem")],
                              capture_output=True, text=True, timeout=60)
        assert half.returncode == 2 and "--tls-key" in half.stderr, half.stderr
    finally:
        server.terminate()
        server.wait(timeout=30)
print("1 passed, 0 failed")
