#!/usr/bin/env bash
# helios-bench.sh N: N full-length games (half_time 300, 6000 cycles) of helios-base
# against itself on each server, the real rcssserver 19 and ours, alternating, each in
# its own private network namespace (the settings and the match runner are .ci/helios.sh's;
# no extra time, no penalties). It prints a markdown table with both servers side by
# side: goals per game, play-mode counts per game (each change into the mode counted,
# from the .rcg's `(playmode ...)` lines), the ball's half during play_on (the .rcg's
# show lines: ball x < 0 is the left team's half) and helios-base's " lost " complaints.
# A benchmark, not CI. Progress goes to stderr, one line per game. HELIOS_KEEP=1 keeps
# the logs; HELIOS_BENCH_TIMEOUT is the seconds a game may take (default 400);
# HELIOS_BENCH_HALF_TIME (default 300) shortens the games, to try the script.
set -euo pipefail
# shellcheck source=../.ci/helios.sh
. "$(dirname "$0")/../.ci/helios.sh"

n=${1:-5}
case $n in '' | *[!0-9]* | 0) helios_fail "usage: $0 N (games on each server, N >= 1)" ;; esac
helios_need
work=$(mktemp -d /tmp/helios-bench.XXXXXX)
trap helios_cleanup EXIT
trap 'exit 130' INT TERM HUP

# One game's figures as key=value words.
game_stats() {
  local dir=$1 rcg rcl lost cards
  rcg=$(helios_rcg "$dir") || return 1
  rcl=${rcg%.rcg}.rcl
  lost=$(cat "$dir/A.err" "$dir/B.err" 2>/dev/null | grep -c " lost " || true)
  cards=$(grep -c "(referee yellow_card_" "$rcl" 2>/dev/null || true)
  awk -v lost="$lost" -v cards="$cards" '
    /^\(playmode / {
      m = $3; sub(/\)$/, "", m)
      if (m == mode) next
      mode = m
      f = m; sub(/_[lr]$/, "", f)
      if (f == "foul_charge" || f == "foul_push") f = "foul"
      else if (f == "back_pass" || f == "free_kick_fault" || f == "catch_fault" || f == "illegal_defense") f = "violation"
      count[f]++
      next
    }
    /^\(show / {
      t = $2 + 0; if (t > cycles) cycles = t
      if (mode == "play_on") { x = $4 + 0; if (x < 0) left++; else if (x > 0) right++ }
      next
    }
    /^\(team / { l = $5; r = $6; sub(/\)/, "", r) }
    END {
      printf "cycles=%d goals_l=%d goals_r=%d", cycles, l, r
      n = split("goal foul violation free_kick indirect_free_kick kick_in offside goal_kick corner_kick", k, " ")
      for (i = 1; i <= n; i++) printf " %s=%d", k[i], count[k[i]]
      printf " ball_left=%d ball_right=%d lost=%d cards=%d\n", left, right, lost, cards
    }' "$rcg"
}

for i in $(seq "$n"); do
  for name in rcssserver lockerroom; do
    dir="$work/$name-$i"
    t0=$SECONDS
    helios_match "$name" "$dir" "${HELIOS_BENCH_HALF_TIME:-300}" "${HELIOS_BENCH_TIMEOUT:-400}" 2>"$dir.err" || {
      cat "$dir.err" >&2
      helios_fail "game $i on $name did not run"
    }
    stats=$(game_stats "$dir")
    echo "$name $stats end=$HELIOS_END wall=$((SECONDS - t0))" >>"$work/games.txt"
    echo "game $i $name: $stats end=$HELIOS_END wall=$((SECONDS - t0))s" >&2
  done
done

awk -v n="$n" '
  {
    s = ($1 == "rcssserver") ? 1 : 2
    for (i = 2; i <= NF; i++) {
      split($i, kv, "=")
      if (kv[1] == "end") { if (kv[2] == "itself") ended[s]++; continue }
      sum[s, kv[1]] += kv[2]
    }
    split($3, a, "="); split($4, b, "="); gl = a[2] + 0; gr = b[2] + 0
    if (gl > gr) lw[s]++; else if (gl < gr) rw[s]++; else dr[s]++
  }
  function per(s, k) { return sprintf("%.1f", sum[s, k] / n) }
  function row(label, k) { printf "| %s | %s | %s |\n", label, per(1, k), per(2, k) }
  function half(s) {
    t = sum[s, "ball_left"] + sum[s, "ball_right"]
    return t ? sprintf("%.1f %% / %.1f %%", 100 * sum[s, "ball_left"] / t, 100 * sum[s, "ball_right"] / t) : "-"
  }
  END {
    printf "| per game (%d games each) | rcssserver 19 | lockerroom |\n", n
    print "|---|---|---|"
    row("cycles", "cycles")
    printf "| goals (left + right) | %.1f (%d-%d) | %.1f (%d-%d) |\n", \
      (sum[1, "goals_l"] + sum[1, "goals_r"]) / n, sum[1, "goals_l"], sum[1, "goals_r"], \
      (sum[2, "goals_l"] + sum[2, "goals_r"]) / n, sum[2, "goals_l"], sum[2, "goals_r"]
    printf "| left wins / draws / right wins | %d / %d / %d | %d / %d / %d |\n", lw[1], dr[1], rw[1], lw[2], dr[2], rw[2]
    row("fouls (foul_charge, foul_push)", "foul")
    row("yellow cards (.rcl)", "cards")
    row("other violations (back_pass, free_kick_fault, catch_fault)", "violation")
    row("free kicks", "free_kick")
    row("indirect free kicks", "indirect_free_kick")
    row("kick-ins", "kick_in")
    row("offsides", "offside")
    row("goal kicks", "goal_kick")
    row("corner kicks", "corner_kick")
    printf "| ball in the left / right half, play_on | %s | %s |\n", half(1), half(2)
    row("helios-base \" lost \" complaints", "lost")
    printf "| ended by itself after time_over | %d of %d | %d of %d |\n", ended[1], n, ended[2], n
    row("wall seconds", "wall")
  }' "$work/games.txt"

if [ "${HELIOS_KEEP:-0}" = 1 ]; then
  echo "logs in $work" >&2
else
  rm -rf "$work"
fi
