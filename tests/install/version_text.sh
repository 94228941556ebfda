# shellcheck shell=bash
# Sourced by the install tests: expected_version_text SOURCE VERSION prints what --version must
# say, from project(VERSION) (passed by CMake) and git's own account of the checkout, read now.
expected_version_text() {
  local commit
  commit=$(git -C "$1" describe --always --dirty 2>/dev/null) || commit=unknown
  echo "armbench $2 (commit $commit)"
}

# check_version BINARY EXPECTED: BINARY --version prints EXPECTED and exits 0.
check_version() {
  local out
  out=$("$1" --version) || { echo "FAIL: $1 --version exited $?"; return 1; }
  if [ "$out" != "$2" ]; then
    echo "FAIL: $1 --version said '$out', expected '$2' (the source's git describe now: is the build older than the tree?)"
    return 1
  fi
  echo "ok: $1 --version: $out"
}
