// The coach-rl match viewer: draws a timeline (see coach-host/src/view/timeline.rs) on a canvas.
// The timeline comes from an inline <script id="timeline"> (an exported file) or from
// timeline.json; a live timeline then grows by server-sent events from live?from=N.
// After every draw, <pre id="drawn"> holds what was drawn where, in canvas pixels, and
// body[data-frame] the frame shown: tests read them. ?frame=N opens paused at frame N.
'use strict';
(function () {
  const VERSION = 1;
  const COLORS = { Yellow: '#f2c40f', Blue: '#1e6eff' };
  const ROLE_NAMES = { Attacker: 'attacker', Defender: 'defender', Goalkeeper: 'goalkeeper' };
  const ROLE_LETTERS = { Attacker: 'A', Defender: 'D', Goalkeeper: 'G' };
  const SCALE = 500; // canvas pixels per metre
  const TRAIL = 45; // frames of ball trail
  const TRAIL_BREAK = 0.15; // metres: a longer jump is a restart, not motion

  const $ = (id) => document.getElementById(id);
  const field = $('field');
  const ctx = field.getContext('2d');
  const bar = $('bar');
  const barCtx = bar.getContext('2d');

  let T = null;
  let events = []; // {frame, event}
  let changes = []; // {frame, team, formation}
  let cur = 0;
  let pos = 0; // fractional frame while playing
  let playing = false;
  let following = false;
  let speed = 1;
  let lastTick = null;
  let streamed = 0; // frames received over the live stream

  const px = (x) => field.width / 2 + x * SCALE;
  const py = (y) => field.height / 2 - y * SCALE;
  const clamp = (v, lo, hi) => Math.max(lo, Math.min(hi, v));

  function teamName(team) {
    return team === 'Yellow' ? 'yellow' : 'blue';
  }

  function indexFrame(f) {
    for (const e of f.events) events.push({ frame: f.index, event: e });
    const prev = T.frames.length > 1 ? T.frames[T.frames.length - 2] : null;
    for (const team of ['yellow', 'blue']) {
      if (f.formations[team] && (!prev || prev.formations[team] !== f.formations[team])) {
        changes.push({ frame: f.index, team: team, formation: f.formations[team] });
      }
    }
  }

  function fieldPath(c, g) {
    const L = g.length / 2, W = g.width / 2, k = g.corner_leg, G = g.goal_width / 2, D = g.goal_depth;
    const pts = [[-L + k, W], [L - k, W], [L, W - k], [L, G], [L + D, G], [L + D, -G], [L, -G], [L, -W + k],
      [L - k, -W], [-L + k, -W], [-L, -W + k], [-L, -G], [-L - D, -G], [-L - D, G], [-L, G], [-L, W - k]];
    c.beginPath();
    pts.forEach(([x, y], i) => (i ? c.lineTo(px(x), py(y)) : c.moveTo(px(x), py(y))));
    c.closePath();
  }

  function drawField(g) {
    const L = g.length / 2, W = g.width / 2, t = g.wall_thickness;
    ctx.fillStyle = '#0b0d0f';
    ctx.fillRect(0, 0, field.width, field.height);
    ctx.fillStyle = '#30343a';
    ctx.fillRect(px(-L - g.goal_depth - t), py(W + t), (g.length + 2 * (g.goal_depth + t)) * SCALE, (g.width + 2 * t) * SCALE);
    fieldPath(ctx, g);
    ctx.fillStyle = '#1d5c34';
    ctx.fill();
    ctx.strokeStyle = '#f4f4f4';
    ctx.lineWidth = 2;
    ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(px(0), py(W));
    ctx.lineTo(px(0), py(-W));
    ctx.moveTo(px(-L), py(g.goal_width / 2));
    ctx.lineTo(px(-L), py(-g.goal_width / 2));
    ctx.moveTo(px(L), py(g.goal_width / 2));
    ctx.lineTo(px(L), py(-g.goal_width / 2));
    ctx.stroke();
    ctx.beginPath();
    ctx.arc(px(0), py(0), g.center_radius * SCALE, 0, 2 * Math.PI);
    ctx.stroke();
    const aw = g.goal_area_width, ad = g.goal_area_depth;
    ctx.strokeRect(px(-L), py(aw / 2), ad * SCALE, aw * SCALE);
    ctx.strokeRect(px(L - ad), py(aw / 2), ad * SCALE, aw * SCALE);
    ctx.fillStyle = '#f4f4f4';
    for (const s of [-1, 1]) {
      ctx.beginPath();
      ctx.arc(px(s * (L - g.penalty_mark_distance)), py(0), 3, 0, 2 * Math.PI);
      ctx.fill();
      for (const u of [-1, 1]) {
        const mx = px(s * g.free_ball_mark[0]), my = py(u * g.free_ball_mark[1]);
        ctx.fillRect(mx - 6, my - 1, 12, 2);
        ctx.fillRect(mx - 1, my - 6, 2, 12);
      }
    }
  }

  function drawGoalColors(f, g) {
    const L = g.length / 2, G = g.goal_width / 2, D = g.goal_depth;
    const left = f.yellow_left ? 'Yellow' : 'Blue';
    const right = f.yellow_left ? 'Blue' : 'Yellow';
    ctx.globalAlpha = 0.35;
    ctx.fillStyle = COLORS[left];
    ctx.fillRect(px(-L - D), py(G), D * SCALE, 2 * G * SCALE);
    ctx.fillStyle = COLORS[right];
    ctx.fillRect(px(L), py(G), D * SCALE, 2 * G * SCALE);
    ctx.globalAlpha = 1;
  }

  function drawTrail(i) {
    ctx.strokeStyle = 'rgba(255, 160, 60, 0.8)';
    ctx.lineWidth = 2;
    ctx.beginPath();
    let prev = null;
    for (let j = Math.max(0, i - TRAIL); j <= i; j++) {
      const b = T.frames[j].ball;
      if (b && prev && Math.hypot(b[0] - prev[0], b[1] - prev[1]) < TRAIL_BREAK) {
        ctx.lineTo(px(b[0]), py(b[1]));
      } else if (b) {
        ctx.moveTo(px(b[0]), py(b[1]));
      }
      prev = b;
    }
    ctx.stroke();
  }

  function drawRobot(r, g) {
    const s = g.robot_size * SCALE;
    ctx.save();
    ctx.translate(px(r.x), py(r.y));
    ctx.rotate(-r.heading);
    ctx.fillStyle = COLORS[r.team];
    ctx.fillRect(-s / 2, -s / 2, s, s);
    ctx.strokeStyle = '#111';
    ctx.lineWidth = 1.5;
    ctx.strokeRect(-s / 2, -s / 2, s, s);
    ctx.fillStyle = '#111';
    ctx.beginPath();
    ctx.moveTo(s * 0.18, -s * 0.3);
    ctx.lineTo(s * 0.48, 0);
    ctx.lineTo(s * 0.18, s * 0.3);
    ctx.closePath();
    ctx.fill();
    ctx.restore();
    const label = r.id + (r.role ? ' ' + ROLE_LETTERS[r.role] : '');
    ctx.font = 'bold 13px sans-serif';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'bottom';
    ctx.lineWidth = 3;
    ctx.strokeStyle = '#000';
    ctx.strokeText(label, px(r.x), py(r.y) - s * 0.72);
    ctx.fillStyle = COLORS[r.team];
    ctx.fillText(label, px(r.x), py(r.y) - s * 0.72);
  }

  function drawBall(b, g) {
    ctx.fillStyle = '#ff7a00';
    ctx.beginPath();
    ctx.arc(px(b[0]), py(b[1]), Math.max(3, g.ball_radius * SCALE), 0, 2 * Math.PI);
    ctx.fill();
  }

  function clockText(f) {
    const inHalf = Math.max(0, f.time - (f.half - 1) * T.half_secs);
    const m = Math.floor(inHalf / 60), s = inHalf - 60 * m;
    return (f.half === 1 ? '1st' : '2nd') + ' half ' + String(m).padStart(2, '0') + ':' + s.toFixed(1).padStart(4, '0');
  }

  function drawBar() {
    const n = Math.max(1, T.frames.length - 1);
    const w = bar.width, h = bar.height;
    const x = (frame) => (frame / n) * (w - 2) + 1;
    barCtx.fillStyle = '#22272c';
    barCtx.fillRect(0, 0, w, h);
    for (const { frame, event } of events) {
      const tall = event.kind === 'goal' || event.kind === 'half_time' || event.kind === 'full_time';
      barCtx.fillStyle = event.kind === 'penalty_kick' ? '#ff4040'
        : event.kind === 'goal' ? COLORS[event.team] : event.kind === 'free_ball' ? '#dddddd' : '#888888';
      barCtx.fillRect(x(frame) - 1, tall ? 0 : 6, 2, tall ? h / 2 : h / 2 - 6);
    }
    for (const c of changes) {
      barCtx.fillStyle = c.team === 'yellow' ? COLORS.Yellow : COLORS.Blue;
      barCtx.fillRect(x(c.frame), c.team === 'yellow' ? h / 2 + 2 : h * 0.75 + 1, 1, h / 4 - 3);
    }
    barCtx.fillStyle = '#ffffff';
    barCtx.fillRect(x(cur) - 1, 0, 2, h);
  }

  function listItem(text, frame, future) {
    const li = document.createElement('li');
    li.textContent = text;
    if (future) li.className = 'future';
    li.addEventListener('click', () => seek(frame));
    return li;
  }

  function drawPanel(f) {
    $('goals-yellow').textContent = f.score[0];
    $('goals-blue').textContent = f.score[1];
    $('clock').textContent = clockText(f);
    $('frameno').textContent = 'frame ' + cur + ' / ' + (T.frames.length - 1);
    const roles = $('roles');
    roles.replaceChildren();
    for (const r of f.robots) {
      const tr = document.createElement('tr');
      for (const text of [teamName(r.team) + ' ' + r.id, r.role ? ROLE_NAMES[r.role] : '-']) {
        const td = document.createElement('td');
        td.textContent = text;
        td.className = 'team-' + teamName(r.team);
        tr.appendChild(td);
      }
      roles.appendChild(tr);
    }
    const now = $('formation-now');
    now.replaceChildren();
    for (const team of ['yellow', 'blue']) {
      let since = 0;
      for (const c of changes) if (c.team === team && c.frame <= cur) since = c.frame;
      const div = document.createElement('div');
      div.className = 'team-' + team;
      div.textContent = team + ': ' + (f.formations[team]
        ? f.formations[team] + ' since ' + (since * T.frame_dt).toFixed(1) + ' s' : 'not recorded');
      now.appendChild(div);
    }
    const past = (list) => list.filter((e) => e.frame <= cur).slice(-8).reverse();
    $('formations').replaceChildren(...past(changes).map((c) =>
      listItem((c.frame * T.frame_dt).toFixed(1) + ' s  ' + c.team + ' ' + c.formation, c.frame, false)));
    $('events').replaceChildren(...past(events).map((e) =>
      listItem(e.event.time.toFixed(1) + ' s  ' + e.event.text, e.frame, false)));
  }

  function draw() {
    if (!T || T.frames.length === 0) return;
    cur = clamp(cur, 0, T.frames.length - 1);
    const f = T.frames[cur], g = T.field;
    drawField(g);
    drawGoalColors(f, g);
    drawTrail(cur);
    for (const r of f.robots) drawRobot(r, g);
    if (f.ball) drawBall(f.ball, g);
    drawPanel(f);
    drawBar();
    $('scrub').max = T.frames.length - 1;
    $('scrub').value = cur;
    $('play').innerHTML = playing ? '&#10074;&#10074;' : '&#9654;';
    const rect = field.getBoundingClientRect();
    const L = g.length / 2, W = g.width / 2, G = g.goal_width / 2, D = g.goal_depth;
    const drawn = {
      frame: cur,
      index: f.index,
      time: f.time,
      canvas: { width: field.width, height: field.height, left: rect.left, top: rect.top, css_width: rect.width, css_height: rect.height },
      field_rect: [px(-L), py(W), px(L), py(-W)],
      goals: [[px(-L - D), py(G), px(-L), py(-G)], [px(L), py(G), px(L + D), py(-G)]],
      ball: f.ball ? [px(f.ball[0]), py(f.ball[1])] : null,
      robots: f.robots.map((r) => ({ team: r.team, id: r.id, px: px(r.x), py: py(r.y), role: r.role })),
    };
    $('drawn').textContent = JSON.stringify(drawn);
    document.body.dataset.frame = String(cur);
  }

  function seek(frame) {
    cur = clamp(Math.round(frame), 0, T.frames.length - 1);
    pos = cur;
    following = T.live && cur === T.frames.length - 1 && playing;
    draw();
  }

  function setPlaying(on) {
    playing = on;
    if (on && cur >= T.frames.length - 1 && !T.live) cur = 0;
    pos = cur;
    lastTick = null;
    following = on && T.live && cur === T.frames.length - 1;
    draw();
    if (on) requestAnimationFrame(tick);
  }

  function tick(now) {
    if (!playing) return;
    if (lastTick !== null) {
      const last = T.frames.length - 1;
      if (following) {
        pos = last;
      } else {
        pos += ((now - lastTick) / 1000) * speed / T.frame_dt;
        if (pos >= last) {
          pos = last;
          if (T.live) following = true;
          else playing = false;
        }
      }
      if (Math.floor(pos) !== cur || !playing) {
        cur = Math.floor(pos);
        draw();
      }
    }
    lastTick = now;
    if (playing) requestAnimationFrame(tick);
  }

  function connectLive() {
    const source = new EventSource('live?from=' + T.frames.length);
    source.addEventListener('frame', (msg) => {
      const f = JSON.parse(msg.data);
      if (f.index !== T.frames.length) return;
      streamed += 1;
      document.body.dataset.streamed = String(streamed);
      T.frames.push(f);
      indexFrame(f);
      if (following) {
        cur = T.frames.length - 1;
        pos = cur;
        draw();
      } else {
        $('scrub').max = T.frames.length - 1;
        $('frameno').textContent = 'frame ' + cur + ' / ' + (T.frames.length - 1);
      }
    });
    source.addEventListener('end', () => {
      source.close();
      T.live = false;
      if (following) playing = false;
      $('status').textContent = 'full time';
      draw();
    });
    source.onerror = () => {
      $('status').textContent = T.live ? 'live (reconnecting)' : $('status').textContent;
    };
    $('status').textContent = 'live';
  }

  function wireControls() {
    $('play').addEventListener('click', () => setPlaying(!playing));
    $('back').addEventListener('click', () => { playing = false; seek(cur - 1); });
    $('fwd').addEventListener('click', () => { playing = false; seek(cur + 1); });
    $('speed').addEventListener('change', (e) => { speed = Number(e.target.value) || 1; });
    $('scrub').addEventListener('input', (e) => seek(Number(e.target.value)));
    bar.addEventListener('click', (e) => {
      const rect = bar.getBoundingClientRect();
      seek(((e.clientX - rect.left) / rect.width) * (T.frames.length - 1));
    });
    document.addEventListener('keydown', (e) => {
      if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
      else if (e.key === 'ArrowLeft') { playing = false; seek(cur - 1); }
      else if (e.key === 'ArrowRight') { playing = false; seek(cur + 1); }
      else if (e.key === 'Home') seek(0);
      else if (e.key === 'End') seek(T.frames.length - 1);
    });
  }

  async function load() {
    const inline = document.getElementById('timeline');
    if (inline) {
      T = JSON.parse(inline.textContent);
    } else {
      const response = await fetch('timeline.json', { cache: 'no-store' });
      if (!response.ok) throw new Error('timeline.json: HTTP ' + response.status);
      T = await response.json();
    }
    if (T.version !== VERSION) throw new Error('timeline version ' + T.version + ', this page reads ' + VERSION);
    const frames = T.frames;
    T.frames = [];
    for (const f of frames) {
      T.frames.push(f);
      indexFrame(f);
    }
    $('name-yellow').textContent = T.teams.yellow;
    $('name-blue').textContent = T.teams.blue;
    wireControls();
    const params = new URLSearchParams(location.search);
    const wanted = params.get('frame');
    if (wanted !== null && /^[0-9]+$/.test(wanted)) {
      cur = Number(wanted);
    }
    if (T.live) connectLive();
    if (wanted === null && T.live) {
      cur = Math.max(0, T.frames.length - 1);
      playing = true;
      following = true;
      requestAnimationFrame(tick);
    }
    draw();
    if (wanted === null && !T.live && T.frames.length > 1) setPlaying(true);
    document.body.dataset.ready = 'yes';
  }

  load().catch((e) => {
    $('status').textContent = 'error: ' + e.message;
    document.body.dataset.error = e.message;
  });
})();
