#!/usr/bin/env bash
# helios-base against itself, a short synch-mode match on each server: the real
# rcssserver 19 (../shared/reference) and ours (`lockerroom server`). Each match runs in
# its own private network namespace, so nothing but loopback is reachable and the ports
# cannot collide. For each server it checks, from the server's own game log (.rcg):
#   - all 22 players got in: the most players with a state other than 0 (enabled) in
#     any one show line. The .rcg is the server's own record of who is on the pitch:
#     it does not depend on what or when the clients print, and it is the same format
#     on both servers. The most in one line, not the last line, because helios-base
#     says (bye) at time_over and a server may show it gone after that;
#   - the match played at least 600 cycles (the latest show line's time);
# and, from helios-base's stderr, that its complaint lines containing " lost " on ours
# are at most the count on rcssserver + 10.
# It prints one line per server:
#   HELIOS server=NAME players=22 cycles=700 lost=N score=L-R end=itself
# and fails when the server did not end by itself (end=stuck or end=timeout, see
# helios_match).
#
# Environment: HELIOS_HALF_TIME (seconds, i.e. tens of cycles; default 35, 2 x 350
# cycles), HELIOS_TIMEOUT (seconds a match may take; default 75), HELIOS_KEEP=1 keeps
# the logs (they are kept anyway when a check fails).
#
# Sourced (`. .ci/helios.sh`), it only defines the functions; scripts/helios-bench.sh
# uses them.
set -euo pipefail

HELIOS_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
REF="$HELIOS_ROOT/../shared/reference"
RCSS="$REF/rcssserver/bin/rcssserver"
HELIOS_BIN="$REF/helios-base/bin"
OURS="$HELIOS_ROOT/target/release/lockerroom"

helios_fail() {
  echo "helios: error: $*" >&2
  exit 1
}

# Every tool and binary the matches need, each named when missing.
helios_need() {
  local t
  for t in unshare ip setsid ps awk grep; do
    command -v "$t" >/dev/null 2>&1 || helios_fail "'$t' is missing (the matches need it: a private network namespace each, and their processes watched)"
  done
  [ "$(id -u)" -eq 0 ] || helios_fail "unshare -n needs root"
  [ -x "$RCSS" ] || helios_fail "the real rcssserver is missing: $RCSS"
  [ -x "$HELIOS_BIN/start.sh" ] || helios_fail "helios-base's start.sh is missing: $HELIOS_BIN/start.sh"
  [ -x "$HELIOS_BIN/sample_player" ] || helios_fail "helios-base's sample_player is missing: $HELIOS_BIN/sample_player"
  [ -x "$HELIOS_BIN/sample_coach" ] || helios_fail "helios-base's sample_coach is missing: $HELIOS_BIN/sample_coach"
  if [ ! -x "$OURS" ]; then
    (cd "$HELIOS_ROOT" && cargo build --release --bin lockerroom) || helios_fail "cannot build $OURS"
  fi
}

# The process groups of the matches started; the EXIT trap ends them all.
HELIOS_GROUPS=()
helios_cleanup() {
  local g
  for g in "${HELIOS_GROUPS[@]}"; do kill -TERM -- "-$g" 2>/dev/null || true; done
  sleep 0.3
  for g in "${HELIOS_GROUPS[@]}"; do kill -KILL -- "-$g" 2>/dev/null || true; done
  HELIOS_GROUPS=()
}

# The match inside the namespace: $1 the log folder, then the server command. The
# server runs in the background; once its player port is open, start.sh brings in
# HELIOS_A, then HELIOS_B (goalie, ten players, online coach each; every client's
# stdout/stderr goes to that team's files). Then it waits for the server to end by
# itself (auto_mode: game_over_wait after time_over).
# shellcheck disable=SC2016
HELIOS_INNER='
set -u
dir=$1; shift
ip link set lo up
cd "$dir"
"$@" >server.out 2>&1 &
srv=$!
echo "$srv" >server.pid
for _ in $(seq 100); do
  grep -q ":1770 " /proc/net/udp 2>/dev/null && break
  sleep 0.1
done
"'"$HELIOS_BIN"'/start.sh" -h 127.0.0.1 -p 6000 -t HELIOS_A >A.out 2>A.err
"'"$HELIOS_BIN"'/start.sh" -h 127.0.0.1 -p 6000 -t HELIOS_B >B.out 2>B.err
wait "$srv"
echo $? >server.rc
'

# helios_match NAME DIR HALF_TIME TIMEOUT: one match of helios-base against itself on
# server NAME (rcssserver or lockerroom), logs in DIR. Sets HELIOS_END to how it ended:
#   itself   the server exited by itself (auto_mode's game_over_wait after time_over);
#   stuck    every helios-base client had quit (they say (bye) at time_over) and the
#            server was still running ${HELIOS_GRACE}s later: it got SIGTERM, which
#            rcssserver and ours both answer by closing their logs;
#   timeout  the match went on past TIMEOUT seconds: SIGTERM too.
# Returns 1 only when the server could not be started or its logs are missing.
HELIOS_GRACE=${HELIOS_GRACE:-5}
HELIOS_END=""
helios_match() {
  local name=$1 dir=$2 half=$3 timeout=$4
  mkdir -p "$dir/conf"
  local settings=(
    server::synch_mode=true server::auto_mode=true
    server::connect_wait=200 server::kick_off_wait=20 server::game_over_wait=10
    "server::half_time=$half" server::nr_extra_halfs=0 server::penalty_shoot_outs=false
    "server::game_log_dir=$dir" "server::text_log_dir=$dir"
    server::game_log_fixed=true server::game_log_fixed_name=match
    server::text_log_fixed=true server::text_log_fixed_name=match
  )
  local cmd
  case $name in
    rcssserver) cmd=(env "RCSS_CONF_DIR=$dir/conf" "$RCSS" "${settings[@]}") ;;
    lockerroom) cmd=("$OURS" server --synch --bind 127.0.0.1 "${settings[@]}") ;;
    *) helios_fail "unknown server $name" ;;
  esac
  # setsid: the namespace's shell leads a new session and process group (its pid),
  # which the server and every helios-base process join; unshare -n then execs it in
  # a private network namespace.
  setsid unshare -n bash -c "$HELIOS_INNER" helios-match "$dir" "${cmd[@]}" </dev/null >"$dir/inner.out" 2>&1 &
  local pid=$!
  HELIOS_GROUPS+=("$pid")
  HELIOS_END=itself
  local deadline=$((SECONDS + timeout)) seen=0 gone_at="" clients
  while kill -0 "$pid" 2>/dev/null; do
    clients=$(ps -o comm= -s "$pid" 2>/dev/null | grep -c '^sample_' || true)
    if [ "$clients" -gt 0 ]; then
      seen=1
      gone_at=""
    elif [ "$seen" = 1 ] && [ -z "$gone_at" ]; then
      gone_at=$SECONDS
    fi
    if [ -n "$gone_at" ] && [ $((SECONDS - gone_at)) -ge "$HELIOS_GRACE" ]; then
      HELIOS_END=stuck
    elif [ "$SECONDS" -ge "$deadline" ]; then
      HELIOS_END=timeout
    fi
    if [ "$HELIOS_END" != itself ]; then
      kill -TERM "$(cat "$dir/server.pid" 2>/dev/null)" 2>/dev/null || true
      local t
      for t in $(seq 50); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.2
      done
      break
    fi
    sleep 0.5
  done
  # The players left over (they quit some seconds after the server) go.
  helios_cleanup
  case $HELIOS_END in
    stuck) echo "helios: $name: every helios-base client had quit, but the server was still running ${HELIOS_GRACE}s later (it did not end by itself); stopped it with SIGTERM" >&2 ;;
    timeout) echo "helios: $name: the match did not end within ${timeout}s; stopped the server with SIGTERM" >&2 ;;
    itself)
      if [ "$(cat "$dir/server.rc" 2>/dev/null || echo none)" != 0 ]; then
        echo "helios: $name: the server exited with status $(cat "$dir/server.rc" 2>/dev/null || echo unknown); see $dir/server.out" >&2
        return 1
      fi
      ;;
  esac
}

# The game log of a match folder.
helios_rcg() {
  local f
  f=$(ls "$1"/*.rcg 2>/dev/null | head -1)
  [ -n "$f" ] || { echo "helios: no .rcg in $1" >&2; return 1; }
  echo "$f"
}

# helios_stats DIR: "players=N cycles=N lost=N score=L-R" for a match folder.
helios_stats() {
  local dir=$1 rcg
  rcg=$(helios_rcg "$dir") || return 1
  local lost
  lost=$(cat "$dir/A.err" "$dir/B.err" 2>/dev/null | grep -c " lost " || true)
  awk -v lost="$lost" '
    /^\(show / {
      t = $2 + 0; if (t > cycles) cycles = t
      # each player: ((l 1) TYPE STATE ... ; STATE 0 is a player not in the match
      n = 0; s = $0
      while (match(s, /\(\([lr] [0-9]+\) [0-9]+ [0-9a-fx]+/)) {
        split(substr(s, RSTART, RLENGTH), f, " ")
        if (f[4] != "0") n++
        s = substr(s, RSTART + RLENGTH)
      }
      if (n > most) most = n
    }
    /^\(team / { l = $5; r = $6; sub(/\)/, "", r) }
    END {
      printf "players=%d cycles=%d lost=%d score=%s-%s\n", most, cycles, lost, (l == "" ? 0 : l), (r == "" ? 0 : r)
    }' "$rcg"
}

helios_field() { # helios_field "k1=v1 k2=v2" k2 -> v2
  local kv
  for kv in $1; do
    if [ "${kv%%=*}" = "$2" ]; then echo "${kv#*=}"; return; fi
  done
}

helios_main() {
  helios_need
  local half=${HELIOS_HALF_TIME:-35} timeout=${HELIOS_TIMEOUT:-75}
  local work
  work=$(mktemp -d /tmp/helios-ci.XXXXXX)
  trap helios_cleanup EXIT
  trap 'exit 130' INT TERM HUP
  local failed=0 name stats players cycles lost ref_lost=""
  for name in rcssserver lockerroom; do
    if ! helios_match "$name" "$work/$name" "$half" "$timeout"; then
      failed=1
      continue
    fi
    if ! stats=$(helios_stats "$work/$name"); then
      failed=1
      continue
    fi
    echo "HELIOS server=$name $stats end=$HELIOS_END"
    if [ "$HELIOS_END" != itself ]; then
      echo "helios: $name: the server did not end by itself after time_over (auto_mode, game_over_wait=10)" >&2
      failed=1
    fi
    players=$(helios_field "$stats" players)
    cycles=$(helios_field "$stats" cycles)
    lost=$(helios_field "$stats" lost)
    if [ "$players" -ne 22 ]; then
      echo "helios: $name: at most $players of 22 players were in the match in any show line of $(helios_rcg "$work/$name")" >&2
      failed=1
    fi
    if [ "$cycles" -lt 600 ]; then
      echo "helios: $name: the match played $cycles cycles, fewer than 600" >&2
      failed=1
    fi
    if [ "$name" = rcssserver ]; then
      ref_lost=$lost
    elif [ -n "$ref_lost" ] && [ "$lost" -gt $((ref_lost + 10)) ]; then
      echo "helios: $name: helios-base printed $lost \" lost \" complaints, more than rcssserver's $ref_lost + 10 (see $work/$name/[AB].err)" >&2
      failed=1
    elif [ -z "$ref_lost" ]; then
      echo "helios: $name: no rcssserver count to compare the \" lost \" complaints with" >&2
      failed=1
    fi
  done
  if [ "$failed" -ne 0 ]; then
    echo "helios: FAILED; the logs are in $work" >&2
    exit 1
  fi
  if [ "${HELIOS_KEEP:-0}" = 1 ]; then
    echo "helios: logs in $work"
  else
    rm -rf "$work"
  fi
}

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  helios_main "$@"
fi
