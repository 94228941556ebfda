#!/usr/bin/env python3
"""Runs the Python client against a real armbench-server on a free loopback port and checks
that what it assembles from the stream matches the run summary."""
import re
import subprocess
import sys

server_binary, client_script = sys.argv[1], sys.argv[2]
server = subprocess.Popen([server_binary, "--listen", "127.0.0.1:0", "--workers", "1"],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
try:
    port = None
    for line in server.stdout:
        match = re.search(r"\(port (\d+)\)", line)
        if match:
            port = match.group(1)
            break
    assert port, "the server did not say which port it listens on"
    out = subprocess.run([sys.executable, client_script, "--server", f"127.0.0.1:{port}",
                          "--preset", "paper-arm3", "--controller", "proposed_known",
                          "--duration", "0.5"],
                         capture_output=True, text=True, timeout=120)
    print(out.stdout, out.stderr)
    assert out.returncode == 0, f"client exit {out.returncode}"
    # paper-arm3: dt 1e-5, decimation 100 → 0.5 s gives 500 samples of 3 joints.
    assert "500 samples of 3 joints, end END_REASON_COMPLETED" in out.stdout, out.stdout
    assert re.search(r"rms_e_pre_fault\s+\d", out.stdout), out.stdout

    bad = subprocess.run([sys.executable, client_script, "--server", f"127.0.0.1:{port}",
                          "--preset", "no-such-preset"], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 1 and "INVALID_ARGUMENT" in bad.stderr, bad.stderr
finally:
    server.terminate()
    server.wait(timeout=30)
print("1 passed, 0 failed")
