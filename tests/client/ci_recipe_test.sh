#!/usr/bin/env bash
# The CI recipe (docs/suites.md), run as written against a real armbench-server with a temporary store:
# a job on main stores its suite run (--tag branch=main); a job on a branch compares with it
# (--baseline store:branch=main) and passes when the branch changed nothing, fails (exit 1, the
# claim-failed status) when it lowered the proposed law's gain k. Usage: ARMBENCH SERVER SUITE.
set -euo pipefail
armbench=$1 server_binary=$2 suite=$3
tmp=$(mktemp -d)
server_pid=
cleanup() {
  [ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT

# The shared server with its store (one per CI installation).
# Its log line names the port it listens on; the rest of its log is drained.
mkfifo "$tmp/log"
"$server_binary" --listen 127.0.0.1:0 --workers 2 --store "$tmp/results.db" >"$tmp/log" 2>&1 &
server_pid=$!
exec 3<"$tmp/log"
port=
while IFS= read -r line <&3; do
  if [[ $line =~ \(port\ ([0-9]+)\) ]]; then port=${BASH_REMATCH[1]}; break; fi
done
[ -n "$port" ] || { echo "the server did not start"; exit 1; }
cat <&3 >/dev/null &
server=127.0.0.1:$port

# 1. The job on main: the suite, its runs stored with the branch's tag.
"$armbench" --server "$server" --tag branch=main --tag commit=main1 bench "$suite" --no-progress
# 2. A job on a branch that changed nothing: every case within its tolerances of main's.
"$armbench" --server "$server" --tag branch=topic --tag commit=topic1 \
  bench "$suite" --baseline store:branch=main --no-progress | tee "$tmp/unchanged.txt"
grep -q "PASS  proposed within 5% of the baseline" "$tmp/unchanged.txt"
# 3. A job on a branch that lowered the gain: the regression fails the job.
sed 's/controller.proposed.k=100/controller.proposed.k=20/' "$suite" >"$tmp/regressed.yaml"
status=0
"$armbench" --server "$server" --tag branch=topic --tag commit=topic2 \
  bench "$tmp/regressed.yaml" --baseline store:branch=main --no-progress >"$tmp/regressed.txt" || status=$?
cat "$tmp/regressed.txt"
[ "$status" -eq 1 ] || { echo "a regression passed (exit $status)"; exit 1; }
grep -q "FAIL  proposed within 5% of the baseline" "$tmp/regressed.txt"
# The history of the main branch's runs, from the same store.
"$armbench" --server "$server" history --tag branch=main --metric rms_e
echo "ci recipe: main stored, unchanged branch passed, regressed branch failed"
