#!/usr/bin/env bash
# Players as services across machines, for real: network namespaces as hosts, veth
# links between them, all inside a private network and mount namespace of this script's
# own (nothing outside it is touched; the namespaces and their addresses go with it).
#
#   host S  (10.0.1.1, 10.0.2.1): the server (`lockerroom server`, synch mode) and
#           team Beta (its own router on S's loopback);
#   host A1 (10.0.1.2, 10.0.3.1): a zenoh router (`lockerroom router`) and Alpha 1-6;
#   host A2 (10.0.2.2, 10.0.3.2): a router peered with A1's over the A1-A2 link, and
#           Alpha 7-11.
#
# The match is played. At cycle CUT_AT the A1-A2 link goes down; at RESTORE_AT it comes
# back. A tap on A1's router records every Alpha message (sender, cycle, and the
# players' telemetry: their formation belief). What must hold:
#   - the match plays out (RESULT, every cycle), no player dies;
#   - during the cut, A1 hears (almost) nothing from A2's players: the cut is real;
#   - after the restore the bus reconnects by itself: all eleven are heard on A1 again
#     before the match ends (usually 30-45 cycles after the restore; one run in six
#     took ~380: a router's reconnect sometimes waits ~3 s, not yet understood);
#   - the formation beliefs agree within 50 cycles of RESTORE_AT, from every player's
#     own reports (a tap on each host's router).
# It prints
#   MULTIHOST cut_at=C restored_at=R a2_heard_during_cut=N rejoined_at=J beliefs_agree_at=B result=...
# and exits 1 when a check fails.
#
# Environment: MULTIHOST_KEEP=1 keeps the work folder. Needs root (or user namespaces),
# `ip`, `unshare`.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BIN="$ROOT/target/release/lockerroom"
CUT_AT="${MULTIHOST_CUT_AT:-400}"
RESTORE_AT="${MULTIHOST_RESTORE_AT:-700}"
HALF_TIME="${MULTIHOST_HALF_TIME:-60}"  # seconds: 600 cycles a half

fail() {
  echo "multihost: error: $*" >&2
  exit 1
}

for t in ip unshare mount; do
  command -v "$t" >/dev/null 2>&1 || fail "\`$t\` is missing (iproute2 / util-linux)"
done
[ -x "$BIN" ] || fail "$BIN is missing: run \`cargo build --release --bin lockerroom\` first"

if [ -z "${LOCKERROOM_MULTIHOST_INNER:-}" ]; then
  # A network namespace of our own (nothing else is reachable or touched) and a mount
  # namespace, so `ip netns` keeps its names in a private /run/netns.
  export LOCKERROOM_MULTIHOST_INNER=1
  exec unshare --net --mount --propagation private bash "$0" "$@"
fi

WORK="$(mktemp -d /tmp/lockerroom-multihost.XXXXXX)"
mkdir -p /run/netns
mount -t tmpfs tmpfs /run/netns
PIDS=()
cleanup() {
  local rc=$?
  # Each PID is the background subshell of `on`; the program it started (through
  # `ip netns exec`) is that subshell's child, and outlives it unless killed too.
  for p in "${PIDS[@]}"; do
    pkill -TERM -P "$p" 2>/dev/null || true
    kill "$p" 2>/dev/null || true
  done
  sleep 0.5
  for p in "${PIDS[@]}"; do
    pkill -KILL -P "$p" 2>/dev/null || true
    kill -9 "$p" 2>/dev/null || true
  done
  for h in S A1 A2; do ip netns del "$h" 2>/dev/null || true; done
  if [ "$rc" -ne 0 ] || [ -n "${MULTIHOST_KEEP:-}" ]; then
    echo "multihost: logs kept in $WORK" >&2
  else
    rm -rf "$WORK"
  fi
}
trap cleanup EXIT

# --- the hosts and their links
for h in S A1 A2; do
  ip netns add "$h"
  ip -n "$h" link set lo up
  # A link whose carrier is gone takes its routes with it, as a pulled cable does to a
  # host that notices: a connect across it then fails at once (ENETUNREACH) and is
  # retried, instead of hanging ~3 s in ARP before EHOSTUNREACH.
  ip netns exec "$h" sysctl -q -w net.ipv4.conf.all.ignore_routes_with_linkdown=1
  ip netns exec "$h" sysctl -q -w net.ipv4.conf.default.ignore_routes_with_linkdown=1
done
link() { # link HOST_A IF_A ADDR_A HOST_B IF_B ADDR_B
  ip link add "$2" netns "$1" type veth peer name "$5" netns "$4"
  ip -n "$1" addr add "$3/24" dev "$2"
  ip -n "$4" addr add "$6/24" dev "$5"
  ip -n "$1" link set "$2" up
  ip -n "$4" link set "$5" up
}
link S s-a1 10.0.1.1 A1 a1-s 10.0.1.2
link S s-a2 10.0.2.1 A2 a2-s 10.0.2.2
link A1 a1-a2 10.0.3.1 A2 a2-a1 10.0.3.2
on() { local h=$1; shift; ip netns exec "$h" "$@"; }

# A router's zenoh settings: scouting off, a 1 s lease so a dead link is noticed within
# the cut, and a reconnect tried every 50 ms (a router retries a peer router; the
# players retry their local router every 100 ms, bus/src/settings.rs).
cat >"$WORK/router.json5" <<'EOF'
{
  scouting: { multicast: { enabled: false }, delay: 0 },
  connect: { retry: { period_init_ms: 20, period_max_ms: 50, period_increase_factor: 2 } },
  transport: { link: { tx: { lease: 1000 } } },
}
EOF

export LOCKERROOM_TEAM_KEY="multihost-team-key-$(od -An -N8 -tx8 /dev/urandom | tr -d ' ')"
export RUST_LOG="${RUST_LOG:-warn}"
export NO_COLOR=1

# --- host S: the server
on S "$BIN" server --synch --seed 7 --bind 0.0.0.0 server::port=6000 server::coach_port=6001 \
  server::olcoach_port=6002 server::auto_mode=true "server::half_time=$HALF_TIME" \
  server::kick_off_wait=30 server::connect_wait=1200 server::nr_extra_halfs=0 \
  server::penalty_shoot_outs=false "server::game_log_dir=$WORK/" "server::text_log_dir=$WORK/" \
  >"$WORK/server.out" 2>"$WORK/server.err" &
PIDS+=($!)

# --- the routers: A1's listens on its loopback (its players) and on the A1-A2 link;
# A2's listens on its loopback and connects to A1's across the link.
on A1 "$BIN" router --config "$WORK/router.json5" --listen tcp/127.0.0.1:7447 \
  --listen tcp/10.0.3.1:7447 >"$WORK/r1.out" 2>"$WORK/r1.err" &
PIDS+=($!)
on A2 "$BIN" router --config "$WORK/router.json5" --listen tcp/127.0.0.1:7447 \
  --connect tcp/10.0.3.1:7447 >"$WORK/r2.out" 2>"$WORK/r2.err" &
PIDS+=($!)

wait_line() { # wait_line FILE TEXT SECONDS
  local i
  for ((i = 0; i < $3 * 10; i++)); do
    grep -q -- "$2" "$1" 2>/dev/null && return 0
    sleep 0.1
  done
  fail "no \`$2\` in $1 within $3 s: $(tail -5 "$1" 2>/dev/null)"
}
wait_line "$WORK/server.out" "SERVER player=6000" 20
wait_line "$WORK/r1.out" "ROUTER listening" 20
wait_line "$WORK/r2.out" "ROUTER listening" 20

# --- a tap on each host's router, from the start: A1's shows what crosses the link,
# the two together show every player's own reports of its belief.
on A1 "$BIN" bus tap --team Alpha --router tcp/127.0.0.1:7447 >"$WORK/tap.out" 2>"$WORK/tap.err" &
PIDS+=($!)
on A2 "$BIN" bus tap --team Alpha --router tcp/127.0.0.1:7447 >"$WORK/tap2.out" 2>"$WORK/tap2.err" &
PIDS+=($!)

# --- Alpha 1-6 on A1, then Alpha 7-11 on A2 (numbers go in connection order), then Beta
on A1 "$BIN" team --team Alpha --host 10.0.1.1 --port 6000 --first 1 --players 6 \
  --comms bus --router tcp/127.0.0.1:7447 >"$WORK/a1.out" 2>"$WORK/a1.err" &
PIDS+=($!)
wait_line "$WORK/a1.out" "players=6 connected" 60
on A2 "$BIN" team --team Alpha --host 10.0.2.1 --port 6000 --first 7 --players 5 \
  --comms bus --router tcp/127.0.0.1:7447 >"$WORK/a2.out" 2>"$WORK/a2.err" &
PIDS+=($!)
wait_line "$WORK/a2.out" "players=5 connected" 60
on S env -u LOCKERROOM_TEAM_KEY "$BIN" team --team Beta --host 127.0.0.1 --port 6000 \
  --comms bus >"$WORK/b.out" 2>"$WORK/b.err" &
PIDS+=($!)
wait_line "$WORK/b.out" "players=11 connected" 60

# --- the cut, on the server's time line as the tap sees it
latest() { grep -o ' cycle=[0-9]*' "$WORK/tap.out" 2>/dev/null | tail -1 | cut -d= -f2; }
wait_cycle() { # wait_cycle C SECONDS
  local i c
  for ((i = 0; i < $2 * 20; i++)); do
    c=$(latest)
    if [ -n "$c" ] && [ "$c" -ge "$1" ]; then echo "$c"; return 0; fi
    sleep 0.05
  done
  fail "the match did not reach cycle $1 within $2 s (tap at ${c:-none})"
}
cut_at=$(wait_cycle "$CUT_AT" 120)
ip -n A1 link set a1-a2 down
restored_at=$(wait_cycle "$RESTORE_AT" 120)
ip -n A1 link set a1-a2 up

wait_line "$WORK/server.out" "RESULT " 180
result=$(grep "RESULT " "$WORK/server.out")
# The teams leave by themselves at time_over.
for f in a1 a2 b; do wait_line "$WORK/$f.err" "all players left" 40; done

# --- the checks, from the tap's record
deaths=$(cat "$WORK"/a1.err "$WORK"/a2.err "$WORK"/b.err | grep -c " died; restarting" || true)
# Across the link, from A1's tap: what A1 heard from A2's players during the cut, and
# when all eleven were heard on A1 again (the bus reconnected by itself).
read -r a2_during rejoined < <(awk -v cut="$cut_at" -v res="$restored_at" '
  {
    s = ""; c = ""; u = ""
    for (i = 1; i <= NF; i++) {
      if ($i ~ /^sender=/) s = substr($i, 8)
      if ($i ~ /^cycle=/ && c == "") c = substr($i, 7) + 0
      if ($i ~ /^unum=/) u = substr($i, 6)
    }
    if (s == "" || c == "") next
    # Heard from A2 (players 7-11) well inside the cut: after the 1 s lease, before the restore.
    if (s + 0 >= 7 && c > cut + 150 && c < res) during++
    if (u != "" && c >= res && !(u in first)) {
      first[u] = c; n++
      if (n == 11 && rejoin == "") rejoin = c
    }
  }
  END { printf "%d %s\n", during + 0, (rejoin == "" ? "-" : rejoin) }
' "$WORK/tap.out")
# The beliefs, from every player's own telemetry on its own host's router: the first
# cycle from the restore on at which all eleven have reported and all say the same.
agree=$(cat "$WORK/tap.out" "$WORK/tap2.out" | awk -v res="$restored_at" '
  {
    c = ""; u = ""; f = ""
    for (i = 1; i <= NF; i++) {
      if ($i ~ /^cycle=/ && c == "") c = substr($i, 7) + 0
      if ($i ~ /^unum=/) u = substr($i, 6)
      if ($i ~ /^formation=/) f = substr($i, 11)
    }
    if (u != "" && f != "" && c >= res) print c, u, f
  }' | sort -n | awk '
  # Reads to the end (no early exit): under pipefail, sort would die of SIGPIPE.
  found { next }
  {
    belief[$2] = $3
    n = 0; same = 1; first = ""
    for (k in belief) { n++; if (first == "") first = belief[k]; else if (belief[k] != first) same = 0 }
    if (n == 11 && same) { print $1; found = 1 }
  }
  END { if (!found) print "-" }')

echo "MULTIHOST cut_at=$cut_at restored_at=$restored_at a2_heard_during_cut=$a2_during rejoined_at=$rejoined beliefs_agree_at=$agree deaths=$deaths $result"
[ "$deaths" -eq 0 ] || fail "$deaths players died"
[ "$a2_during" -le 5 ] || fail "A1 heard A2's players $a2_during times during the cut: the link was not cut"
[ "$rejoined" != "-" ] || fail "not all eleven were heard again on A1 after the restore: the bus did not reconnect"
[ "$agree" != "-" ] || fail "the eleven did not agree on the formation after the restore"
[ $((agree - restored_at)) -le 50 ] || fail "beliefs agreed $((agree - restored_at)) cycles after the restore (> 50)"
cycles=$(echo "$result" | grep -o 'cycles=[0-9]*' | cut -d= -f2)
[ "$cycles" -ge $((HALF_TIME * 20)) ] || fail "the match ended at cycle $cycles"
echo "multihost: ok"
