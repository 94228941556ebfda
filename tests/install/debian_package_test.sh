#!/usr/bin/env bash
# install.debian_package: `make deb`'s package (CPack, from the built tree) holds the binaries, the
# models, the systemd unit and its defaults file (a conffile), depends on the libraries
# dpkg-shlibdeps found and on packages.txt's [run] group; systemd-analyze finds nothing wrong in
# the unit (where it exists); unpacked into a scratch root, its server starts with the defaults
# file's flags, exits as the unit's restart policy expects, and its armbench and armbench-server
# report the version. Usage: BUILD SOURCE VERSION.
set -euo pipefail
build=$1 source=$2 version=$3
source "$(dirname "$0")/version_text.sh"
scratch=$(mktemp -d)
server_pid=
cleanup() {
  [ -z "$server_pid" ] || kill "$server_pid" 2>/dev/null || true
  rm -rf "$scratch"
}
trap cleanup EXIT

(cd "$scratch" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$scratch/packages") \
  >"$scratch/cpack.log" 2>&1 || { cat "$scratch/cpack.log"; exit 1; }
debs=("$scratch"/packages/*.deb)
if [ "${#debs[@]}" -ne 1 ] || [ ! -f "${debs[0]}" ]; then
  echo "FAIL: expected one package, got: ${debs[*]}"; cat "$scratch/cpack.log"; exit 1
fi
deb=${debs[0]}
echo "ok: $(basename "$deb") ($(du -h "$deb" | cut -f1))"

failed=0
dpkg-deb --contents "$deb" | awk '{ print $NF }' >"$scratch/contents"
for f in ./usr/bin/armbench ./usr/bin/armbench-server ./lib/systemd/system/armbench-server.service \
         ./etc/default/armbench-server ./usr/share/armbench/models/panda.urdf \
         ./usr/share/armbench/models/ur5.urdf ./usr/lib/python3/dist-packages/armbench/__init__.py \
         ./usr/lib/python3/dist-packages/armbench/v1/armbench_pb2.py \
         ./usr/lib/python3/dist-packages/armbench/v1/armbench_pb2_grpc.py; do
  grep -qxF -- "$f" "$scratch/contents" || { echo "FAIL: not in the package: $f"; failed=1; }
done
# The development files are make install's, not the package's.
if grep -E '^\./usr/(include|lib/cmake)/|\.a$' "$scratch/contents"; then
  echo "FAIL: development files in the package"; failed=1
fi

depends=$(dpkg-deb --field "$deb" Depends)
echo "Depends: $depends"
# From dpkg-shlibdeps: the C library and gRPC's, which both binaries link.
for p in libc6 'libgrpc\+\+'; do
  grep -qE "(^|, )${p}[^,]* \(>=" <<<"$depends" || { echo "FAIL: no versioned dependency on $p"; failed=1; }
done
# packages.txt's [run] group, read here independently of CMake.
while read -r p; do
  grep -qE "(^|, )$p(,|$| )" <<<"$depends" || { echo "FAIL: no dependency on $p"; failed=1; }
done < <(awk '/^\[.*\]$/ { group = $0; next } /^#/ || NF == 0 { next } group == "[run]" { print $1 }' \
         "$source/packages.txt")
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles >"$scratch/conffiles"
grep -qxF /etc/default/armbench-server "$scratch/conffiles" \
  || { echo "FAIL: /etc/default/armbench-server is not a conffile"; failed=1; }
[ "$failed" -eq 0 ] || exit 1
echo "ok: contents, dependencies, conffiles"

root=$scratch/root
dpkg -x "$deb" "$root"
if command -v systemd-analyze >/dev/null; then
  # The unit as the package installs it, in $root: its ExecStart binary is the package's, and the
  # units it orders itself after are this system's (copied in: --root reads nothing outside).
  mkdir -p "$root/usr/lib/systemd/system"
  cp -a /lib/systemd/system/. "$root/usr/lib/systemd/system/"
  systemd-analyze verify --man=no --root="$root" /lib/systemd/system/armbench-server.service \
    >"$scratch/verify.log" 2>&1 || { cat "$scratch/verify.log"; echo "FAIL: systemd-analyze verify"; exit 1; }
  if [ -s "$scratch/verify.log" ]; then
    cat "$scratch/verify.log"; echo "FAIL: systemd-analyze verify reported the above"; exit 1
  fi
  echo "ok: systemd-analyze verify armbench-server.service"
else
  echo "skipped: systemd-analyze verify (systemd-analyze is not installed)"
fi

# The defaults file's flags start the packaged server (its address and store moved into the
# scratch directory: a free loopback port, $scratch/ for /var/lib/armbench/), which drains and
# exits 0 on SIGTERM.
ARMBENCH_SERVER_FLAGS=
# shellcheck source=/dev/null  # the package's defaults file
source "$root/etc/default/armbench-server"
flags=$(sed -E "s#--listen [^ ]+#--listen 127.0.0.1:0#; s#/var/lib/armbench/#$scratch/#g" \
        <<<"$ARMBENCH_SERVER_FLAGS")
grep -qF -- "--listen 127.0.0.1:0" <<<"$flags" \
  || { echo "FAIL: the defaults file's ARMBENCH_SERVER_FLAGS has no --listen: '$ARMBENCH_SERVER_FLAGS'"; exit 1; }
mkfifo "$scratch/server.log"
# shellcheck disable=SC2086  # the flags split on spaces, as systemd's $ARMBENCH_SERVER_FLAGS does
"$root/usr/bin/armbench-server" $flags >"$scratch/server.log" 2>&1 &
server_pid=$!
exec 3<"$scratch/server.log"
port='' log=''
while IFS= read -r line <&3; do  # until its "listening on … (port N)" line, or its exit
  log+="$line"$'\n'
  if [[ $line =~ \(port\ ([0-9]+)\) ]]; then port=${BASH_REMATCH[1]}; break; fi
done
[ -n "$port" ] || { printf '%s' "$log"; echo "FAIL: the server did not start with: $flags"; exit 1; }
cat <&3 >/dev/null &
kill -TERM "$server_pid"
status=0
wait "$server_pid" || status=$?
server_pid=
[ "$status" -eq 0 ] || { echo "FAIL: the server exited $status on SIGTERM"; exit 1; }
echo "ok: the defaults file's flags start the server ($flags), SIGTERM stops it (exit 0)"

# The unit's restart policy against the packaged server's exit statuses: a refused flag's is
# among those never restarted, a failed start's (a store it cannot open) is not.
unit=$root/lib/systemd/system/armbench-server.service
prevented=" $(sed -n 's/^RestartPreventExitStatus=//p' "$unit") "
refused=0
"$root/usr/bin/armbench-server" --workers 0 >/dev/null 2>&1 || refused=$?
[[ $refused -ne 0 && $prevented == *" $refused "* ]] \
  || { echo "FAIL: a refused flag exits $refused, not in RestartPreventExitStatus=$prevented"; exit 1; }
failed_start=0
"$root/usr/bin/armbench-server" --listen 127.0.0.1:0 --store "$scratch/no/such/dir/results.db" \
  >/dev/null 2>&1 || failed_start=$?
[[ $failed_start -ne 0 && $prevented != *" $failed_start "* ]] \
  || { echo "FAIL: a failed start exits $failed_start, which the unit would not restart"; exit 1; }
grep -qx 'RestartForceExitStatus=75' "$unit" || { echo "FAIL: exit 75 does not force a restart"; exit 1; }
echo "ok: the unit restarts a failed start (exit $failed_start), not a refused flag (exit $refused)"

expected=$(expected_version_text "$source" "$version")
check_version "$root/usr/bin/armbench" "$expected"
check_version "$root/usr/bin/armbench-server" "$expected"
# The packaged Python module, where Debian's python3 finds it under /usr: its version is the same.
python_version=$(PYTHONPATH="$root/usr/lib/python3/dist-packages" /usr/bin/python3 -c \
  'import armbench; print(armbench.__version__)')
[ "$python_version" = "$version" ] \
  || { echo "FAIL: the packaged Python module says $python_version, the package $version"; exit 1; }
echo "ok: the packaged Python module imports, version $python_version"
