"""An armbench-server process for the Python tests, on a free loopback port."""
import re
import subprocess
import threading


def start_server(binary, *flags):
    """Starts `binary --listen 127.0.0.1:0 FLAGS…`; returns (process, port) once the server has
    said which port it listens on. The rest of its output is read (and dropped) in the
    background, so a full pipe never blocks its logging."""
    server = subprocess.Popen([binary, "--listen", "127.0.0.1:0", *flags],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in server.stdout:
        match = re.search(r"\(port (\d+)\)", line)
        if match:
            threading.Thread(target=server.stdout.read, daemon=True).start()
            return server, match.group(1)
    server.wait(timeout=30)
    raise AssertionError(f"{binary} did not say which port it listens on")
