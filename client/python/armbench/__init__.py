"""armbench: a Python client of the armbench.v1 gRPC API (Debian's python3-grpcio,
python3-protobuf, python3-numpy and python3-yaml).

    import armbench
    with armbench.Client("127.0.0.1:50051") as client:
        run = client.simulate(preset="paper-arm3", overrides={"options.duration": 2})
        run.signals["e"]             # numpy array, samples × 3
        run.metrics["rms_e"]
        runs = client.compare(["proposed", "proposed:k=50"], preset="paper-arm3")
        mine = client.run_controller(lambda obs: -400 * (obs.q - obs.q_ref), preset="paper-arm3")
    run.save("run.npz"); armbench.load("run.npz"); armbench.plot(run)
    # TLS (a server with --tls-cert/--tls-key; tls_cert/tls_key for one with --tls-client-ca):
    armbench.Client("host:50051", tls_ca="ca.pem", tls_cert="me.pem", tls_key="me.key")

Overrides, scenario files and --set paths are one thing: every override travels as a
"PATH=VALUE" entry of the request's `set` field and the server applies it, so a path means in
Python exactly what it means in the CLI and in grpcurl.
"""
import importlib

# The runtime's modules and the Debian packages that provide them: a Python without them (a
# pyenv's or a venv made without --system-site-packages) fails here with what to install, not
# with a bare ModuleNotFoundError from deep inside.
_RUNTIME = {"grpc": "python3-grpcio", "google.protobuf": "python3-protobuf",
            "numpy": "python3-numpy", "yaml": "python3-yaml"}
for _module, _package in _RUNTIME.items():
    try:
        importlib.import_module(_module)
    except ImportError as _missing:
        raise ImportError(
            f"armbench needs the module {_module!r} ({_missing}): install Debian's "
            f"{' '.join(_RUNTIME.values())} (apt-get install {_package} …) and use "
            "/usr/bin/python3, or a venv made with `/usr/bin/python3 -m venv "
            "--system-site-packages`") from None

from armbench._version import __version__  # noqa: E402
from armbench.client import (ArmbenchError, Client, Hold, Observation, Run,  # noqa: E402
                             State, channel_credentials)
from armbench.files import load  # noqa: E402
from armbench.plot import plot  # noqa: E402
from armbench.requests import load_scenario, set_entries  # noqa: E402
from armbench import study  # noqa: E402  (armbench.study.study, sweep, …)

__all__ = ["ArmbenchError", "Client", "Hold", "Observation", "Run", "State", "__version__",
           "channel_credentials", "load", "load_scenario", "plot", "set_entries", "study"]
