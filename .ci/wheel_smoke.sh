#!/usr/bin/env bash
# Wheel smoke test: build gaitstudio's wheel, install it (with its
# dependencies from the package index) in a fresh venv, and from an empty
# folder far from the checkout run `validate`, `run --json`, `tables` and
# `serve` (HTTP answered, then Ctrl-C). Proves the built-in gaits and robots
# ship in the wheel and that nothing needs the checkout.
#
# Usage: .ci/wheel_smoke.sh [PYTHON]   (default python3; a 3.10+ interpreter)
# Exits non-zero, naming the step, on any failure; removes its temp folder.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
python="${1:-python3}"
started=$SECONDS

step() { printf '\n== wheel smoke [%3ds]: %s\n' "$((SECONDS - started))" "$*"; }
fail() {
  printf '\nwheel smoke FAILED: %s\n' "$*" >&2
  exit 1
}

"$python" -c 'import sys; sys.exit(sys.version_info < (3, 10))' 2>/dev/null ||
  fail "'$python' is not a Python 3.10+ interpreter"

# The venv is ~1.2 GB of files. Without a $TMPDIR of the caller's, put it in
# RAM (/dev/shm) when that has room: on a disk mounted with `discard`,
# deleting it took 2.4 min (tmpfs: about a second).
base="${TMPDIR:-/tmp}"
if [[ -z "${TMPDIR:-}" && -w /dev/shm ]] &&
  (($(df -Pk /dev/shm | awk 'NR == 2 { print $4 }') > 4 * 1024 * 1024)); then
  base=/dev/shm
fi
work="$(mktemp -d "$base/gaitstudio-wheel-smoke.XXXXXX")"
server_pid=""

cleanup() {
  local rc=$?
  if [[ -n "$server_pid" ]] && kill -0 "$server_pid" 2>/dev/null; then
    echo "wheel smoke: stopping the server (pid $server_pid)" >&2
    kill -INT "$server_pid" 2>/dev/null || true
    for _ in $(seq 1 50); do
      kill -0 "$server_pid" 2>/dev/null || break
      sleep 0.2
    done
    kill -KILL "$server_pid" 2>/dev/null || true
  fi
  if [[ $rc -ne 0 && -f "$work/serve.log" ]]; then
    echo "--- gaitstudio serve output:" >&2
    cat "$work/serve.log" >&2
  fi
  cd /
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT

# The smoke runs must see only the installed wheel: no checkout on the path,
# no user folders from the environment, the user's data folder in $work.
unset PYTHONPATH GAITSTUDIO_GAITS GAITSTUDIO_ROBOTS
export XDG_DATA_HOME="$work/xdg-data"

step "copy the sources (tracked and new files, no build/ or .venv leftovers)"
mkdir "$work/src"
if git -C "$repo" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  (cd "$repo" && git ls-files -z --cached --others --exclude-standard |
    tar --null -T - --ignore-failed-read -cf - 2>/dev/null) | tar -xf - -C "$work/src"
else
  cp -a "$repo/." "$work/src/"
  rm -rf "$work/src/build" "$work/src/dist" "$work/src/.venv" "$work/src"/*.egg-info
fi

step "fresh venv ($("$python" --version 2>&1), in $work)"
"$python" -m venv "$work/venv"
venv="$work/venv"
py="$venv/bin/python"

step "build the wheel"
"$py" -m pip wheel --no-deps -q -w "$work/dist" "$work/src"
wheel="$(ls "$work"/dist/gaitstudio-*.whl)"
printf 'wheel: %s (%s bytes)\n' "$(basename "$wheel")" "$(stat -c %s "$wheel")"
rm -rf "$work/src" # from here on there is no checkout to fall back on

step "install the wheel and its dependencies"
"$py" -m pip install -q "$wheel"

mkdir "$work/elsewhere"
cd "$work/elsewhere"

step "the installed package and its folders"
"$py" - <<'EOF'
import os
import sys
import sysconfig
from pathlib import Path

import gaitstudio
from gaitstudio.gait.files import builtin_gaits_dir, library_dir, load_library
from gaitstudio.robot.spec import robots_dir

site = Path(sysconfig.get_paths()["purelib"]).resolve()
package = Path(gaitstudio.__file__).resolve().parent
checks = {
    "gaitstudio is imported from site-packages": package.parent == site,
    "the built-in gaits are the wheel's": builtin_gaits_dir() == package / "data" / "gaits",
    "the built-in robots are the wheel's": robots_dir() == package / "data" / "robots",
    "the paper's gaits are there": {"tripod", "wave", "hind"} <= set(load_library()),
    "Save goes to $XDG_DATA_HOME": library_dir()
    == Path(os.environ["XDG_DATA_HOME"]) / "gaitstudio" / "gaits",
}
for what, ok in checks.items():
    print(("ok  " if ok else "BAD ") + what)
print(f"package: {package}\nsave folder: {library_dir()}")
sys.exit(0 if all(checks.values()) else 1)
EOF

step "gaitstudio validate"
cat >mine.yaml <<'EOF'
name: mine
period: 1.2
keyframes:
  - [0, pi, 0, pi, 0, pi]
  - [pi, 0, pi, 0, pi, 0]
EOF
printf 'name: typo\nperoid: 1\nkeyframes: [[0, pi]]\n' >typo.yaml
"$venv/bin/gaitstudio" validate --robot daisy mine.yaml || fail "validate refused a good gait"
if "$venv/bin/gaitstudio" validate typo.yaml 2>validate.err; then
  fail "validate accepted a file with a typo"
fi
grep -q "peroid" validate.err || fail "validate's message does not name the bad field: $(cat validate.err)"

step "gaitstudio run --gait tripod --duration 1 --json (first run: numba compiles the kernels)"
run_started=$SECONDS
"$venv/bin/gaitstudio" run --gait tripod --duration 1 --json >run.json
echo "first run took $((SECONDS - run_started)) s"
"$py" - run.json <<'EOF'
import json
import sys

data = json.load(open(sys.argv[1]))
expected = {"robot": "daisy", "gait": "tripod", "mode": "kinematic", "fell": False}
wrong = {k: data.get(k) for k, v in expected.items() if data.get(k) != v}
if wrong or not data["distance_m"] > 0 or data["duration_s"] != 1.0:
    sys.exit(f"unexpected run JSON: {wrong or data}")
print(f"ok: walked {data['distance_m']} m, {data['unstable_steps']} unstable ticks")
EOF

step "a gait in the user's folder joins the library (run --gait mine)"
mkdir -p "$XDG_DATA_HOME/gaitstudio/gaits"
cp mine.yaml "$XDG_DATA_HOME/gaitstudio/gaits/"
"$venv/bin/gaitstudio" run --gait mine --duration 0.5 --json >mine.json
grep -q '"gait": "mine"' mine.json || fail "run --gait mine: $(cat mine.json)"

step "gaitstudio tables --reduced (the built-in paper gaits)"
"$venv/bin/gaitstudio" tables --help >/dev/null
"$venv/bin/gaitstudio" tables --reduced --jobs 1 --out tables >tables.log 2>&1 ||
  fail "tables: $(cat tables.log)"
for csv in table1_liftoffs.csv table2_stoppage.csv table3_durations.csv search_stats.csv; do
  [[ -s "tables/$csv" ]] || fail "tables did not write $csv"
done

step "gaitstudio serve: answers HTTP, stops on Ctrl-C"
port="$("$py" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
"$venv/bin/gaitstudio" serve --port "$port" >"$work/serve.log" 2>&1 &
server_pid=$!
url=""
for _ in $(seq 1 600); do # up to ~120 s (the physics kernels may compile first)
  kill -0 "$server_pid" 2>/dev/null || fail "serve exited early"
  url="$(sed -n 's/^gaitstudio: serving .* at \(http[^ ]*\).*/\1/p' "$work/serve.log" | head -n 1)"
  if [[ -n "$url" ]] && "$py" -c 'import sys, urllib.request
urllib.request.urlopen(sys.argv[1], timeout=2).read(1)' "$url" 2>/dev/null; then
    break
  fi
  url=""
  sleep 0.2
done
[[ -n "$url" ]] || fail "serve did not answer HTTP within 120 s"
echo "ok: $url answers"
kill -INT "$server_pid"
serve_rc=0
wait "$server_pid" || serve_rc=$?
server_pid=""
[[ $serve_rc -eq 0 ]] || fail "serve exited with $serve_rc after Ctrl-C"
echo "ok: serve stopped cleanly"

step "passed in $((SECONDS - started)) s"
