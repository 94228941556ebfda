"""The README's quick start, run as written: every command of its sh blocks (build/… meaning this
build, the tree's files meaning the source's), then its Python block against a real
armbench-server (its address replaced by the test server's), in WORK_DIR (emptied first) with
its own results store, WORK_DIR/data/armbench/results.db. A command that fails fails the test
with its output. Its last command is the CI recipe over bench/paper.yaml: this test is where
make test checks the paper's claims, and .ci/run shows the store it leaves.

    readme_quickstart_test.py SOURCE_DIR BUILD_DIR WORK_DIR
"""
import os
import json
import re
import shlex
import shutil
import signal
import subprocess
import sys
import urllib.request

from server_process import start_server

SOURCE, BUILD, WORK = sys.argv[1], sys.argv[2], sys.argv[3]


def quick_start_blocks():
    """(language, text) of each fenced block under the README's '## Quick start'."""
    with open(os.path.join(SOURCE, "README.md"), encoding="utf-8") as readme:
        text = readme.read()
    start = text.index("\n## Quick start\n")
    end = text.find("\n## ", start + 1)
    section = text[start:end if end >= 0 else len(text)]
    return re.findall(r"```(\w+)\n(.*?)```", section, flags=re.S)


def resolved(word):
    """A command's word with build/… in this build and a file of the tree in the source."""
    if word.startswith("build/"):
        return os.path.join(BUILD, word[len("build/"):])
    if "/" in word and not word.startswith(("out/", "-")):
        candidate = os.path.join(SOURCE, word)
        if os.path.exists(candidate):
            return candidate
    return word


def serve_dashboard(words, command, env):
    """`armbench dashboard` serves until Ctrl-C: on a port of the system's choosing here (not the
    README's 8080, which a test must not assume free), its runs API must list what the commands
    before it stored, and Ctrl-C must stop it."""
    server = subprocess.Popen(words + ["--http", "127.0.0.1:0"], cwd=WORK, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = server.stdout.readline()
        match = re.search(r" on (https?://\S+?)/? ", line + " ")
        assert match, f"{' '.join(command)} said no address: {line!r} {server.stderr.read()}"
        with urllib.request.urlopen(match.group(1) + "/api/runs", timeout=30) as answer:
            runs = json.load(answer)["runs"]
        assert runs, f"{' '.join(command)} shows no runs"
        print(f"  {match.group(1)}: {len(runs)} runs", flush=True)
    finally:
        server.send_signal(signal.SIGINT)
        code = server.wait(timeout=30)
    assert code == 130, f"{' '.join(command)} exited {code} on Ctrl-C (130 expected)"


def main():
    blocks = quick_start_blocks()
    commands = [shlex.split(line, comments=True) for language, body in blocks if language == "sh"
                for line in body.splitlines()]
    commands = [c for c in commands if c]
    pythons = [body for language, body in blocks if language == "python"]
    assert len(commands) >= 4, f"the quick start lost its commands: {commands}"
    assert pythons, "the quick start lost its Python example"
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    env = dict(os.environ, XDG_DATA_HOME=os.path.join(WORK, "data"))
    for command in commands:
        words = [resolved(w) for w in command]
        print("$", " ".join(command), flush=True)
        if command[1:2] == ["dashboard"]:
            serve_dashboard(words, command, env)
            continue
        done = subprocess.run(words, cwd=WORK, env=env, capture_output=True, text=True,
                              timeout=600)
        assert done.returncode == 0, (
            f"{' '.join(command)} exited {done.returncode}:\n{done.stdout}\n{done.stderr}")
        sys.stdout.write(done.stdout)
    server, port = start_server(os.path.join(BUILD, "server", "armbench-server"))
    try:
        for code in pythons:
            assert "127.0.0.1:50051" in code, "the Python example names no server address"
            code = code.replace("127.0.0.1:50051", f"127.0.0.1:{port}")
            print("python:", code.splitlines()[0], "…", flush=True)
            done = subprocess.run([sys.executable, "-c", code], cwd=WORK, env=env,
                                  capture_output=True, text=True, timeout=300)
            assert done.returncode == 0, f"the Python example failed:\n{done.stderr}"
            assert done.stdout.strip(), "the Python example printed nothing"
    finally:
        server.terminate()
        server.wait(timeout=30)
    print("the README's quick start ran:", len(commands), "commands and", len(pythons),
          "Python block(s)")


if __name__ == "__main__":
    main()
