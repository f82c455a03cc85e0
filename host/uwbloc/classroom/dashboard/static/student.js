// A student's page: its Crazyflie, its localisation source (table 4.1) and the "use UWB" tick,
// greyed while the teacher does not allow UWB.
"use strict";

const cf = decodeURIComponent(location.pathname.split("/").pop());
let key = () => null;
let state = null;
let busy = false;

function say(text, bad) {
  $("message").textContent = text;
  $("message").className = "message" + (bad ? " bad" : "");
}

function render() {
  if (!state) return;
  const s = (state.students || {})[cf];
  const allowed = !!state.uwb_allowed;
  const box = $("use-uwb");
  if (!s) {
    $("connected").textContent = "not in the registry";
    box.disabled = true;
    return;
  }
  box.checked = !!s.use_uwb;
  box.disabled = busy || !allowed || !s.connected;
  $("use-uwb-label").className = "label" + (box.disabled ? " greyed" : "");
  $("use-uwb-note").textContent = !allowed ? "the teacher does not allow UWB: motion capture is used"
    : !s.connected ? "the station is not connected" : "";
  $("source").textContent = s.connected ? SOURCE_NAMES[s.source] + (s.fallback ? " (fallback)" : "") : "–";
  $("source").className = "source " + s.source;
  $("connected").textContent = s.connected ? "connected" : "gone";
  $("student").textContent = s.student || "–";
  $("position").textContent = s.position ? s.position.map((v) => fmt(v, 3)).join(", ") : "–";
  $("attitude").textContent = s.attitude_deg ? s.attitude_deg.map((v) => fmt(v, 1)).join(", ") : "–";
  $("area").textContent = s.area ? `${s.area_state} (x ${fmt(s.area.min[0], 1)}..${fmt(s.area.max[0], 1)}, ` +
    `y ${fmt(s.area.min[1], 1)}..${fmt(s.area.max[1], 1)}, z ${fmt(s.area.min[2], 1)}..${fmt(s.area.max[2], 1)})` : "none set";
  $("area").className = s.area_state === "outside" ? "bad" : "";
  $("status").textContent = s.status + (s.message ? ": " + s.message : "");
  $("rate").textContent = fmt(s.pose_rate_hz, 1) + ", " + fmt(s.latency_ms, 1);
  $("cf-link").textContent = s.link;
  drawRoom($("topview"), state, cf);
  drawHeights($("heights"), state, cf);
  window.uwblocStats.renders += 1;
}

const schedule = renderer(render);

document.addEventListener("DOMContentLoaded", () => {
  $("cf-name").textContent = cf;
  document.title = "uwbloc classroom: " + cf;
  key = secretForm("key", "key-form", "key-input");
  $("use-uwb").addEventListener("change", async (ev) => {
    const want = ev.target.checked;
    ev.target.checked = !want;
    busy = true; render();
    const r = await post("/api/students/" + encodeURIComponent(cf) + "/use_uwb", { use_uwb: want }, key());
    busy = false;
    if (r.ok) say(want ? "use UWB ticked: source " + SOURCE_NAMES[r.data.source] : "use UWB cleared: source " + SOURCE_NAMES[r.data.source]);
    else if (r.status === 401) { say("refused: the station key is missing or wrong", true); $("key-form").hidden = false; }
    else say("refused: " + (r.error || "HTTP " + r.status), true);
    render();
  });
  connectState((s) => { state = s; schedule(); }, showLink);
});
