// uwbloc dashboard: what the teacher's and the students' pages share. Plain JS, no build step.
"use strict";

const SOURCE_COLOURS = { uwb: "#e67e22", mocap: "#2e86de", none: "#9aa0a6" };
const SOURCE_NAMES = { uwb: "UWB", mocap: "motion capture", none: "none" };

// Counters a test (or a curious teacher, in the console) reads: pushes received and pages drawn.
window.uwblocStats = { messages: 0, renders: 0, firstMessage: null, lastMessage: null };

function $(id) { return document.getElementById(id); }

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "class") e.className = v; else if (k === "text") e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

function fmt(v, digits) {
  return v === null || v === undefined ? "–" : Number(v).toFixed(digits === undefined ? 2 : digits);
}

// A secret (the teacher token, a station key) from the page's #fragment, kept for the tab only:
// the fragment never reaches the server's logs, and is removed from the address bar.
function takeSecret(name) {
  const m = location.hash.match(new RegExp("[#&]" + name + "=([^&]+)"));
  if (m) {
    sessionStorage.setItem("uwbloc-" + name, decodeURIComponent(m[1]));
    history.replaceState(null, "", location.pathname);
  }
  return sessionStorage.getItem("uwbloc-" + name);
}

function setSecret(name, value) {
  if (value) sessionStorage.setItem("uwbloc-" + name, value); else sessionStorage.removeItem("uwbloc-" + name);
}

// The form a page shows when it has no secret (or a refused one); returns a getter for the secret.
function secretForm(name, formId, inputId) {
  let secret = takeSecret(name);
  $(formId).hidden = !!secret;
  $(formId).addEventListener("submit", (ev) => {
    ev.preventDefault();
    secret = $(inputId).value.trim() || null;
    setSecret(name, secret);
    $(formId).hidden = !!secret;
  });
  return () => secret;
}

// Draw at most once a frame, however fast the pushes come.
function renderer(render) {
  let pending = false;
  return () => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => { pending = false; render(); });
  };
}

function showLink(up) {
  $("link").textContent = up ? "live" : "teacher unreachable, retrying…";
  $("link").className = "link " + (up ? "up" : "down");
}

async function post(path, body, secret) {
  const headers = { "Content-Type": "application/json" };
  if (secret) headers["Authorization"] = "Bearer " + secret;
  let response;
  try {
    response = await fetch(path, { method: "POST", headers, body: JSON.stringify(body || {}) });
  } catch (e) {
    return { ok: false, status: 0, error: "the teacher does not answer" };
  }
  let data = {};
  try { data = await response.json(); } catch (e) { /* an empty or non-JSON answer */ }
  return { ok: response.ok, status: response.status, error: data.error, data };
}

// The live state over a WebSocket; reconnects by itself when the teacher restarts.
function connectState(onState, onLink) {
  let ws;
  function open() {
    ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
    ws.onopen = () => onLink(true);
    ws.onclose = () => { onLink(false); setTimeout(open, 500); };
    ws.onmessage = (ev) => {
      const s = window.uwblocStats;
      s.messages += 1;
      s.lastMessage = performance.now();
      if (s.firstMessage === null) s.firstMessage = s.lastMessage;
      onState(JSON.parse(ev.data));
    };
  }
  open();
}

// --- the room seen from above (x right, y up) and the height strip

function roomBounds(state) {
  const xs = [], ys = [];
  for (const p of Object.values(state.anchors || {})) { xs.push(p[0]); ys.push(p[1]); }
  for (const s of Object.values(state.students || {})) {
    if (s.area) { xs.push(s.area.min[0], s.area.max[0]); ys.push(s.area.min[1], s.area.max[1]); }
    if (s.position) { xs.push(s.position[0]); ys.push(s.position[1]); }
  }
  if (!xs.length) return { x0: 0, x1: 6, y0: 0, y1: 6 };
  const m = 0.5;
  return { x0: Math.min(...xs) - m, x1: Math.max(...xs) + m, y0: Math.min(...ys) - m, y1: Math.max(...ys) + m };
}

function drawRoom(canvas, state, only) {
  const ctx = canvas.getContext("2d");
  const W = canvas.width, H = canvas.height;
  const b = roomBounds(state);
  const scale = Math.min(W / (b.x1 - b.x0), H / (b.y1 - b.y0));
  const X = (x) => (x - b.x0) * scale, Y = (y) => H - (y - b.y0) * scale;
  ctx.clearRect(0, 0, W, H);
  ctx.strokeStyle = "#e4e6e8"; ctx.lineWidth = 1;
  for (let g = Math.ceil(b.x0); g <= b.x1; g++) { ctx.beginPath(); ctx.moveTo(X(g), 0); ctx.lineTo(X(g), H); ctx.stroke(); }
  for (let g = Math.ceil(b.y0); g <= b.y1; g++) { ctx.beginPath(); ctx.moveTo(0, Y(g)); ctx.lineTo(W, Y(g)); ctx.stroke(); }
  ctx.font = "11px sans-serif";
  for (const [id, p] of Object.entries(state.anchors || {})) {
    const health = (state.anchor_health || {})[id];
    ctx.fillStyle = health && health.state !== "ok" ? "#c0392b" : "#2c3e50";
    ctx.beginPath(); ctx.moveTo(X(p[0]), Y(p[1]) - 7); ctx.lineTo(X(p[0]) - 6, Y(p[1]) + 5);
    ctx.lineTo(X(p[0]) + 6, Y(p[1]) + 5); ctx.closePath(); ctx.fill();
    ctx.fillText(id, X(p[0]) + 7, Y(p[1]) + 4);
  }
  for (const [cf, s] of Object.entries(state.students || {})) {
    if (only && cf !== only) continue;
    if (s.area) {
      ctx.setLineDash([4, 3]); ctx.strokeStyle = s.area_state === "outside" ? "#c0392b" : "#7f8c8d";
      ctx.strokeRect(X(s.area.min[0]), Y(s.area.max[1]), (s.area.max[0] - s.area.min[0]) * scale,
                     (s.area.max[1] - s.area.min[1]) * scale);
      ctx.setLineDash([]);
    }
    if (s.mocap && s.pose_source === "uwb") {  // the cameras' view beside a UWB pose: its error at a glance
      ctx.strokeStyle = "#2e86de"; ctx.beginPath();
      ctx.moveTo(X(s.mocap[0]) - 4, Y(s.mocap[1])); ctx.lineTo(X(s.mocap[0]) + 4, Y(s.mocap[1]));
      ctx.moveTo(X(s.mocap[0]), Y(s.mocap[1]) - 4); ctx.lineTo(X(s.mocap[0]), Y(s.mocap[1]) + 4); ctx.stroke();
    }
    if (!s.position) continue;
    const x = X(s.position[0]), y = Y(s.position[1]);
    ctx.beginPath(); ctx.arc(x, y, 7, 0, 2 * Math.PI);
    if (s.connected) { ctx.fillStyle = SOURCE_COLOURS[s.pose_source] || SOURCE_COLOURS.none; ctx.fill(); }
    ctx.lineWidth = s.area_state === "outside" ? 3 : 1;
    ctx.strokeStyle = !s.connected ? "#9aa0a6" : s.area_state === "outside" ? "#c0392b" : "#2c3e50";
    ctx.stroke(); ctx.lineWidth = 1;
    ctx.fillStyle = "#2c3e50";
    ctx.fillText(cf + (s.connected ? "" : " (gone)"), x + 9, y - 6);
  }
}

function drawHeights(canvas, state, only) {
  const ctx = canvas.getContext("2d");
  const W = canvas.width, H = canvas.height, top = 3.0;
  const students = Object.entries(state.students || {}).filter(([cf]) => !only || cf === only);
  const Y = (z) => H - 14 - (Math.max(0, Math.min(top, z)) / top) * (H - 24);
  ctx.clearRect(0, 0, W, H);
  ctx.strokeStyle = "#e4e6e8"; ctx.fillStyle = "#7f8c8d"; ctx.font = "10px sans-serif";
  for (let z = 0; z <= top; z += 1) { ctx.beginPath(); ctx.moveTo(0, Y(z)); ctx.lineTo(W, Y(z)); ctx.stroke(); ctx.fillText(z + " m", 2, Y(z) - 2); }
  const step = W / Math.max(1, students.length + 1);
  students.forEach(([cf, s], i) => {
    const x = step * (i + 1);
    if (s.area) {
      ctx.setLineDash([3, 3]); ctx.strokeStyle = "#7f8c8d";
      ctx.strokeRect(x - 8, Y(s.area.max[2]), 16, Y(s.area.min[2]) - Y(s.area.max[2])); ctx.setLineDash([]);
    }
    ctx.fillStyle = "#2c3e50"; ctx.fillText(cf, x - 10, H - 2);
    if (!s.position) return;
    ctx.beginPath(); ctx.arc(x, Y(s.position[2]), 6, 0, 2 * Math.PI);
    ctx.fillStyle = s.connected ? (SOURCE_COLOURS[s.pose_source] || SOURCE_COLOURS.none) : "#ffffff"; ctx.fill();
    ctx.strokeStyle = s.area_state === "outside" ? "#c0392b" : "#2c3e50"; ctx.stroke();
  });
}
