// The teacher's page: the localisation tab of seed fig. 4.3, the room, the stations.
"use strict";

let token = () => null;
let state = null;
let busy = false;

function say(text, bad) {
  const m = $("message");
  m.textContent = text;
  m.className = "message" + (bad ? " bad" : "");
}

async function write(path, body, done) {
  if (!token()) { $("token-form").hidden = false; }
  busy = true;
  render();
  const r = await post(path, body, token());
  busy = false;
  if (r.ok) say(done);
  else if (r.status === 401) { say("refused: the teacher token is missing or wrong", true); $("token-form").hidden = false; }
  else say("refused: " + (r.error || "HTTP " + r.status), true);
  render();
}

function renderLocalisation(s) {
  const anchors = s.anchors || {};
  const have = Object.keys(anchors).length > 0;
  const selfLocalized = s.anchor_source === "calibration";
  const cal = s.calibration || {};
  // Upon launch only Run and Load are enabled; offset and mirror only for self-localized
  // anchors; Enable UWB only once positions exist (seed 4.2).
  $("run-calibration").disabled = busy || cal.running || !cal.available;
  $("run-calibration").title = cal.available ? "" : "no base station on this teacher (--base-station DEV)";
  $("load-anchors").disabled = busy || cal.running;
  for (const axis of ["x", "y", "z"]) {
    $("offset-" + axis).disabled = busy || !selfLocalized;
    $("apply-" + axis).disabled = busy || !selfLocalized;
  }
  $("mirror").disabled = busy || !selfLocalized;
  $("enable-uwb").disabled = busy || !have;
  $("enable-uwb").checked = !!s.uwb_allowed;
  $("calibrated-tick").hidden = !s.calibrated;
  $("calibration-note").textContent = cal.running ? "running…" : (cal.last || "");
  $("anchor-source").textContent = { none: "no anchor positions yet", calibration: "positions from the self-localization",
                                     file: "positions from a file (offset and mirror disabled)" }[s.anchor_source] || "";
  const body = $("anchor-table").tBodies[0];
  body.replaceChildren(...Object.entries(anchors).map(([id, p]) => {
    const h = (s.anchor_health || {})[id];
    const health = h ? h.state + (Object.keys(h.reports).length ? " (" + Object.keys(h.reports).join(", ") + ")" : "") : "ok";
    return el("tr", { "data-anchor": id }, el("td", { text: id }), el("td", { text: fmt(p[0], 3) }),
              el("td", { text: fmt(p[1], 3) }), el("td", { text: fmt(p[2], 3) }),
              el("td", { text: health, class: h && h.state !== "ok" ? "bad" : "" }));
  }));
}

function renderStations(s) {
  const body = $("station-table").tBodies[0];
  body.replaceChildren(...Object.entries(s.students || {}).map(([cf, v]) => {
    const link = el("a", { href: "/student/" + encodeURIComponent(cf), text: cf });
    const source = SOURCE_NAMES[v.source] + (v.fallback ? " (fallback)" : "");
    return el("tr", { "data-cf": cf, class: v.connected ? "" : "gone" },
      el("td", {}, link), el("td", { text: v.student || "" }),
      el("td", { text: v.connected ? "yes" : "gone", class: "connected" }),
      el("td", { text: source, class: "source " + v.source }),
      el("td", { text: v.use_uwb ? "ticked" : "–" }),
      el("td", { text: fmt(v.pose_rate_hz, 1) }),
      el("td", { text: fmt(v.latency_ms, 1) + " / " + fmt(v.latency_p99_ms, 1) }),
      el("td", { text: v.area ? v.area_state : "none", class: v.area_state === "outside" ? "bad" : "" }),
      el("td", { text: v.status, class: "status " + (v.status === "ok" ? "" : "bad") }),
      el("td", { text: v.message || "", class: "note" }));
  }));
}

function renderOthers(s) {
  const m = s.mocap;
  $("mocap-line").textContent = !m ? "no motion capture" :
    `${m.source}: ${fmt(m.rate_hz, 1)} frames/s, last ${fmt(m.age_ms, 0)} ms ago, ${m.bodies} bodies` +
    (m.error ? ` (${m.error})` : m.healthy ? " (healthy)" : " (outside 80-120 frames/s or stale)");
  const refused = Object.entries(s.refused || {});
  $("refused-line").textContent = refused.length ? "refused: " + refused.map(([k, n]) => `${k} ${n}`).join(", ") : "nothing refused";
  $("events").replaceChildren(...(s.events || []).slice(-8).reverse().map((e) =>
    el("li", { text: new Date(e.t * 1000).toLocaleTimeString() + "  " + e.cf + ": " + e.message })));
}

function render() {
  if (!state) return;
  renderLocalisation(state);
  renderStations(state);
  renderOthers(state);
  drawRoom($("topview"), state);
  drawHeights($("heights"), state);
  window.uwblocStats.renders += 1;
}

const schedule = renderer(render);

document.addEventListener("DOMContentLoaded", () => {
  token = secretForm("token", "token-form", "token-input");
  $("run-calibration").addEventListener("click", () => write("/api/calibrate", {}, "self-localization done"));
  $("load-anchors").addEventListener("click", () => $("anchor-file").click());
  $("anchor-file").addEventListener("change", async () => {
    const f = $("anchor-file").files[0];
    if (!f) return;
    const text = await f.text();
    $("anchor-file").value = "";
    write("/api/anchors", { yaml: text, name: f.name }, "anchor file " + f.name + " loaded");
  });
  for (const axis of ["x", "y", "z"]) {
    $("apply-" + axis).addEventListener("click", () => {
      const v = parseFloat($("offset-" + axis).value);
      if (!isFinite(v)) { say("offset " + axis + ": a number of metres", true); return; }
      write("/api/offset", { [axis]: v }, `offset ${axis} ${v >= 0 ? "+" : ""}${v} m applied`);
    });
  }
  $("mirror").addEventListener("click", () => write("/api/mirror", {}, "mirrored through the xy-plane"));
  $("enable-uwb").addEventListener("change", (ev) => {
    const allowed = ev.target.checked;
    ev.target.checked = !allowed;  // the state, not the click, decides what the box shows
    write("/api/uwb", { allowed }, allowed ? "UWB allowed" : "UWB not allowed");
  });
  connectState((s) => { state = s; schedule(); }, showLink);
});
