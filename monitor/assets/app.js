// lockerroom web monitor: draws frames from the live WebSocket (/ws) or a replay
// (/replay.json) on a canvas. Positions are interpolated between frames so 10 cycles/s
// look smooth. What is drawn is also exposed on window.lockerroom and as data-*
// attributes of the canvas, for tests and tools.
"use strict";

(function () {
  const FIELD_L = 105, FIELD_W = 68, MARGIN = 5;
  const GOAL_W = 14.02, GOAL_D = 2.44, PEN_L = 16.5, PEN_W = 40.32, AREA_L = 5.5, AREA_W = 18.32;
  const CYCLE_MS = 100;
  const COLORS = [{ fill: "#ffd84a", goalie: "#5dd35d", text: "#000" },
                  { fill: "#ff5a5a", goalie: "#c46bff", text: "#000" }];

  const canvas = document.getElementById("field");
  const ctx = canvas.getContext("2d");
  const $ = (id) => document.getElementById(id);
  const state = {
    mode: "live", cycle: 0, playMode: "before_kick_off", score: [0, 0], teams: [null, null],
    players: 0, ball: null, frames: 0, index: 0, playing: true, speed: 1, drawn: 0,
  };
  window.lockerroom = state;

  let prev = null, cur = null, curAt = 0, interval = CYCLE_MS;
  let replay = null, goals = [], clock = 0, lastTick = 0;

  function scale() { return canvas.width / (FIELD_L + 2 * MARGIN); }
  function sx(x) { return (x + FIELD_L / 2 + MARGIN) * scale(); }
  function sy(y) { return (y + FIELD_W / 2 + MARGIN) * scale(); }

  function drawField() {
    const s = scale();
    ctx.fillStyle = "#2f7a36";
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.strokeStyle = "#f4f4f4";
    ctx.lineWidth = Math.max(1, 0.12 * s);
    const rect = (x, y, w, h) => ctx.strokeRect(sx(x), sy(y), w * s, h * s);
    rect(-FIELD_L / 2, -FIELD_W / 2, FIELD_L, FIELD_W);
    ctx.beginPath(); ctx.moveTo(sx(0), sy(-FIELD_W / 2)); ctx.lineTo(sx(0), sy(FIELD_W / 2)); ctx.stroke();
    ctx.beginPath(); ctx.arc(sx(0), sy(0), 9.15 * s, 0, 2 * Math.PI); ctx.stroke();
    for (const side of [-1, 1]) {
      const gx = side * FIELD_L / 2;
      rect(side < 0 ? gx : gx - PEN_L, -PEN_W / 2, PEN_L, PEN_W);
      rect(side < 0 ? gx : gx - AREA_L, -AREA_W / 2, AREA_L, AREA_W);
      ctx.fillStyle = "#dcdcdc";
      ctx.fillRect(sx(side < 0 ? gx - GOAL_D : gx), sy(-GOAL_W / 2), GOAL_D * s, GOAL_W * s);
    }
  }

  function lerp(a, b, t) { return a + (b - a) * t; }
  function lerpAngle(a, b, t) {
    let d = ((b - a + 540) % 360) - 180;
    return a + d * t;
  }

  // The frame to draw: `cur`, with positions moved towards it from `prev`.
  function blended(t) {
    if (!cur) return null;
    if (!prev || t >= 1) return cur;
    const byKey = new Map(prev.p.map((p) => [p[0] * 100 + p[1], p]));
    const p = cur.p.map((q) => {
      const o = byKey.get(q[0] * 100 + q[1]);
      if (!o) return q;
      const r = q.slice();
      r[4] = lerp(o[4], q[4], t); r[5] = lerp(o[5], q[5], t);
      r[6] = lerpAngle(o[6], q[6], t); r[7] = lerpAngle(o[7], q[7], t);
      return r;
    });
    const b = [lerp(prev.b[0], cur.b[0], t), lerp(prev.b[1], cur.b[1], t), cur.b[2], cur.b[3]];
    return Object.assign({}, cur, { p: p, b: b });
  }

  function drawPlayers(f) {
    const s = scale();
    const r = 1.1 * s;
    const showView = $("show-view").checked, showStamina = $("show-stamina").checked;
    for (const p of f.p) {
      const [side, unum, , st, x, y, body, neck, vw, , stamina] = p;
      const c = COLORS[side];
      const goalie = (st & 0x8) !== 0;
      const px = sx(x), py = sy(y);
      if (showView) {
        const dir = (body + neck) * Math.PI / 180, half = vw / 2 * Math.PI / 180;
        ctx.fillStyle = side ? "rgba(255,90,90,0.10)" : "rgba(255,216,74,0.10)";
        ctx.beginPath(); ctx.moveTo(px, py);
        ctx.arc(px, py, 20 * s, dir - half, dir + half); ctx.closePath(); ctx.fill();
      }
      ctx.fillStyle = goalie ? c.goalie : c.fill;
      ctx.beginPath(); ctx.arc(px, py, r, 0, 2 * Math.PI); ctx.fill();
      ctx.lineWidth = goalie ? 0.35 * s : 0.12 * s;
      ctx.strokeStyle = goalie ? "#fff" : "#222";
      ctx.stroke();
      const a = body * Math.PI / 180;
      ctx.strokeStyle = "#111"; ctx.lineWidth = 0.25 * s;
      ctx.beginPath(); ctx.moveTo(px, py); ctx.lineTo(px + Math.cos(a) * r * 1.6, py + Math.sin(a) * r * 1.6); ctx.stroke();
      ctx.fillStyle = c.text;
      ctx.font = `bold ${Math.round(1.3 * s)}px sans-serif`;
      ctx.textAlign = "center"; ctx.textBaseline = "middle";
      ctx.fillText(String(unum), px, py + 0.05 * s);
      if (showStamina) {
        const frac = Math.max(0, Math.min(1, stamina / 8000));
        ctx.fillStyle = "#222"; ctx.fillRect(px - r, py + r * 1.25, 2 * r, 0.35 * s);
        ctx.fillStyle = frac > 0.5 ? "#6f6" : frac > 0.25 ? "#fd4" : "#f55";
        ctx.fillRect(px - r, py + r * 1.25, 2 * r * frac, 0.35 * s);
      }
    }
  }

  function drawBall(f) {
    const s = scale();
    ctx.fillStyle = "#fff"; ctx.strokeStyle = "#000"; ctx.lineWidth = 0.12 * s;
    ctx.beginPath(); ctx.arc(sx(f.b[0]), sy(f.b[1]), 0.6 * s, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
  }

  function updateBoard(f) {
    state.cycle = f.t; state.playMode = f.pm; state.score = [f.sl, f.sr];
    state.teams = [f.tl, f.tr]; state.players = f.p.length; state.ball = { x: f.b[0], y: f.b[1] };
    $("left").textContent = f.tl || "-";
    $("right").textContent = f.tr || "-";
    const score = $("score");
    score.textContent = `${f.sl} - ${f.sr}`;
    score.dataset.left = f.sl; score.dataset.right = f.sr;
    $("cycle").textContent = f.t;
    $("mode").textContent = f.pm;
    canvas.dataset.players = String(f.p.length);
    canvas.dataset.ball = "1";
    canvas.dataset.cycle = String(f.t);
    canvas.dataset.playmode = f.pm;
  }

  function addMessages(f) {
    if (!f.m || !f.m.length) return;
    const ol = $("messages");
    for (const m of f.m) {
      const li = document.createElement("li");
      li.textContent = `${f.t}: ${m}`;
      ol.prepend(li);
    }
    while (ol.children.length > 30) ol.lastChild.remove();
  }

  function render(now) {
    let t = 1;
    if (replay) {
      tickReplay(now);
      t = clock - Math.floor(clock);
    } else if (cur) {
      t = Math.min(1, (now - curAt) / interval);
    }
    const f = blended(t);
    drawField();
    if (f) { drawPlayers(f); drawBall(f); state.drawn += 1; }
    requestAnimationFrame(render);
  }

  function show(f, blend) {
    prev = blend ? (cur || f) : f;
    cur = f;
    updateBoard(f);
    addMessages(f);
  }

  // ---- live ----
  function live() {
    const proto = location.protocol === "https:" ? "wss" : "ws";
    const ws = new WebSocket(`${proto}://${location.host}/ws`);
    $("status").textContent = "connecting";
    ws.onopen = () => { $("status").textContent = "live"; };
    ws.onmessage = (ev) => {
      let f;
      try { f = JSON.parse(ev.data); } catch (e) { return; }
      const now = performance.now();
      if (cur && f.t !== cur.t) {
        // How long one frame lasts: smoothed time between frames, clamped.
        const d = Math.max(20, Math.min(400, now - curAt));
        interval = interval * 0.8 + d * 0.2;
      }
      const b = blended(Math.min(1, (now - curAt) / interval));
      show(f, true);
      if (b) prev = b;
      curAt = now;
      state.frames += 1;
    };
    ws.onclose = () => {
      $("status").textContent = "disconnected, retrying";
      setTimeout(live, 1000);
    };
  }

  // ---- replay ----
  function seekIndex(i) {
    if (!replay || !replay.length) return;
    i = Math.max(0, Math.min(replay.length - 1, Math.floor(i)));
    clock = i;
    state.index = i;
    show(replay[i], false);
    $("seek").value = String(i);
  }

  function seekCycle(c) {
    let i = replay.findIndex((f) => f.t >= c);
    if (i < 0) i = replay.length - 1;
    seekIndex(i);
  }

  function tickReplay(now) {
    const dt = lastTick ? now - lastTick : 0;
    lastTick = now;
    if (!state.playing || !replay.length) return;
    const before = Math.floor(clock);
    clock = Math.min(replay.length - 1, clock + dt * state.speed / CYCLE_MS);
    const i = Math.floor(clock);
    if (i !== before) {
      prev = replay[i];
      cur = replay[Math.min(i + 1, replay.length - 1)];
      state.index = i;
      updateBoard(replay[i]);
      addMessages(replay[i]);
      $("seek").value = String(i);
    } else if (!cur) {
      prev = replay[i]; cur = replay[Math.min(i + 1, replay.length - 1)];
    }
    if (clock >= replay.length - 1) setPlaying(false);
  }

  function setPlaying(on) {
    state.playing = on;
    $("play").textContent = on ? "Pause" : "Play";
  }

  async function startReplay(info) {
    $("replay").hidden = false;
    $("status").textContent = info.title || "replay";
    if (info.errors && info.errors.length) {
      const e = $("errors");
      e.hidden = false;
      e.textContent = `${info.errors.length} bad line(s): ${info.errors[0]}`;
    }
    const res = await fetch("/replay.json");
    replay = await res.json();
    goals = info.goals || [];
    state.frames = replay.length;
    $("seek").max = String(Math.max(0, replay.length - 1));
    $("play").onclick = () => setPlaying(!state.playing);
    $("seek").oninput = (e) => seekIndex(Number(e.target.value));
    $("go").onclick = () => seekCycle(Number($("cycle-input").value));
    $("cycle-input").onchange = () => seekCycle(Number($("cycle-input").value));
    $("speed").onchange = (e) => { state.speed = Number(e.target.value); };
    $("next-goal").onclick = () => {
      const g = goals.find((i) => i > state.index);
      if (g !== undefined) seekIndex(g);
    };
    window.lockerroom.seekCycle = seekCycle;
    seekIndex(0);
  }

  async function main() {
    let info = { mode: "live" };
    try { info = await (await fetch("/info.json")).json(); } catch (e) { /* live */ }
    state.mode = info.mode;
    if (info.mode === "replay") await startReplay(info); else live();
    requestAnimationFrame(render);
  }
  main();
})();
