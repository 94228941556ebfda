"""armbench: a Python client of the armbench.v1 gRPC API (Debian's python3-grpcio,
python3-protobuf, python3-numpy and python3-yaml).

    import armbench
    with armbench.Client("127.0.0.1:50051") as client:
        run = client.simulate(preset="paper-arm3", overrides={"options.duration": 2})
        run.signals["e"]             # numpy array, samples × 3
        run.metrics["rms_e"]
        runs = client.compare(["proposed", "pd"], preset="paper-arm3")
        mine = client.run_controller(lambda obs: -400 * (obs.q - obs.q_ref), preset="paper-arm3")
    # TLS (a server with --tls-cert/--tls-key; tls_cert/tls_key for one with --tls-client-ca):
    armbench.Client("host:50051", tls_ca="ca.pem", tls_cert="me.pem", tls_key="me.key")

Overrides, scenario files and --set paths are one thing: every override travels as a
"PATH=VALUE" entry of the request's `set` field and the server applies it, so a path means in
Python exactly what it means in the CLI and in grpcurl.
"""
# The generated stubs live in another `armbench` directory (build/proto/python/armbench/v1):
# both halves form one package.
from pkgutil import extend_path

__path__ = extend_path(__path__, __name__)

from armbench.client import (ArmbenchError, Client, Observation, Run,  # noqa: E402
                             channel_credentials)
from armbench.requests import load_scenario, set_entries  # noqa: E402

__all__ = ["ArmbenchError", "Client", "Observation", "Run", "channel_credentials", "load_scenario",
           "set_entries"]
