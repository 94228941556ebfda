#!/usr/bin/env python3
"""The armbench Python package as a user installs it: a venv made from Debian's python3 with
--system-site-packages, `pip install --no-deps --no-build-isolation` of the package the build
assembled (no network), then, from another directory and with no PYTHONPATH, an import and a
short simulation against a real armbench-server. And a Python without grpc (hidden from an
isolated interpreter) fails the import with a message naming the Debian packages. And
`cmake --install` puts the package where Debian's python3 looks: PREFIX/lib/python3/dist-packages.

    python_package_test.py PACKAGE_DIR SERVER_BINARY CMAKE BUILD_DIR PROJECT_VERSION
"""
import os
import shutil
import subprocess
import sys
import tempfile

from server_process import start_server

package_dir, server_binary, cmake, build_dir, project_version = sys.argv[1:6]
passed = 0


def check(name, condition, detail=""):
    global passed
    assert condition, f"{name}: {detail}"
    passed += 1


def run(command, cwd, env=None):
    result = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, (f"{' '.join(command)} exited {result.returncode}:\n"
                                    f"{result.stdout}\n{result.stderr}")
    return result


# The environment of a user's shell, without the build's PYTHONPATH.
clean_env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}

with tempfile.TemporaryDirectory() as tmp:
    # pip builds in the source tree (build/, *.egg-info): a copy keeps the build's clean.
    source = os.path.join(tmp, "src")
    shutil.copytree(package_dir, source, ignore=shutil.ignore_patterns("__pycache__", "build",
                                                                       "*.egg-info"))
    venv = os.path.join(tmp, "venv")
    run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", venv], tmp, clean_env)
    python = os.path.join(venv, "bin", "python")
    run([python, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index",
         "--quiet", source], tmp, clean_env)
    shutil.rmtree(source)  # what imports now is the installed copy alone

    elsewhere = os.path.join(tmp, "elsewhere")
    os.mkdir(elsewhere)
    server, port = start_server(server_binary, "--workers", "1")
    try:
        probe = (
            "import armbench, armbench.v1.armbench_pb2 as pb, os, sys\n"
            "print(os.path.dirname(armbench.__file__))\n"
            "import importlib.metadata\n"
            "print(armbench.__version__, importlib.metadata.version('armbench'))\n"
            f"with armbench.Client('127.0.0.1:{port}') as c:\n"
            "    run = c.simulate(preset='paper-arm3', overrides={'options.duration': 0.05})\n"
            "print(run.reason, run['q'].shape[1], len(run['t']), run.metrics['rms_e'])\n")
        out = run([python, "-c", probe], elsewhere, clean_env).stdout.split("\n")
    finally:
        server.terminate()
        server.wait(timeout=30)
    where, version, result = out[0], out[1], out[2].split()
    check("imports from the venv", where.startswith(os.path.join(venv, "lib")), where)
    check("the installed package has its stubs",
          os.path.exists(os.path.join(where, "v1", "armbench_pb2.py")), where)
    check("the installed package has its palette", os.path.exists(os.path.join(where,
                                                                             "palette.json")))
    check("the version is project(VERSION)'s", version.split() == [project_version] * 2,
          (version, project_version))
    check("the run completed", result[0] == "completed", out)
    check("paper-arm3 has 3 joints", result[1] == "3", out)
    # 0.05 s at the preset's sample interval: more than one sample, and a finite metric.
    check("samples came", int(result[2]) > 1, out)
    check("a metric came", float(result[3]) >= 0, out)

# The install rule: PREFIX/lib/python3/dist-packages/armbench/, stubs under v1/ (the Debian
# package ships that directory as /usr/lib/python3/dist-packages/armbench/).
with tempfile.TemporaryDirectory() as prefix:
    run([cmake, "--install", build_dir, "--prefix", prefix], prefix)
    installed = os.path.join(prefix, "lib", "python3", "dist-packages")
    for part in ("__init__.py", "client.py", "palette.json", "_version.py",
                 os.path.join("v1", "armbench_pb2.py"), os.path.join("v1", "armbench_pb2_grpc.py")):
        check(f"installed: armbench/{part}", os.path.exists(os.path.join(installed, "armbench", part)))
    check("installed: no bytecode", not any("__pycache__" in d for d, _, _ in os.walk(installed)))
    where = run(["/usr/bin/python3", "-c", "import armbench; print(armbench.__file__)"], prefix,
                dict(clean_env, PYTHONPATH=installed)).stdout.strip()
    check("installed: imports from there", where.startswith(installed), where)

# Without grpc: an isolated interpreter (-I ignores PYTHONPATH and user site) with a finder
# that refuses grpc, as on a Python that lacks python3-grpcio.
blocker = (
    "import sys\n"
    f"sys.path.insert(0, {package_dir!r})\n"
    "class Hide:\n"
    "    def find_spec(self, name, path=None, target=None):\n"
    "        if name == 'grpc' or name.startswith('grpc.'):\n"
    "            raise ModuleNotFoundError(\"No module named 'grpc'\", name='grpc')\n"
    "sys.meta_path.insert(0, Hide())\n"
    "import armbench\n")
result = subprocess.run(["/usr/bin/python3", "-I", "-c", blocker], capture_output=True,
                        text=True, timeout=60)
check("the import fails without grpc", result.returncode != 0, result.stdout)
last = result.stderr.strip().splitlines()[-1]
check("the error is an ImportError", last.startswith("ImportError: "), last)
for package in ("python3-grpcio", "python3-protobuf", "python3-numpy", "python3-yaml"):
    check(f"the error names {package}", package in last, last)
check("the error says how to get a Python that has them", "--system-site-packages" in last, last)

print(f"python package: {passed} checks passed")
