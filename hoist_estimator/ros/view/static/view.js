// hoist_estimator live view: reads /events (server-sent events), draws the cranes, alarms and
// sensor health. Read-only: the page sends nothing but the GET requests of its files and stream.
"use strict";

const cards = {};        // crane name -> {el, info, trend: [[t, hook_t, sigma_t, plc_t], ...]}
let info = null;
let lastMessage = 0;     // performance.now() of the last state message [ms]
let lastState = null;
const LOST_AFTER_MS = 1500;

function $(root, sel) { return root.querySelector(sel); }
function fmt(x, digits) { return (x === null || x === undefined) ? "---" : x.toFixed(digits); }
function utc(t) {
  if (t === null || t === undefined) return "";
  return new Date(t * 1000).toISOString().substring(11, 19) + " UTC";
}

function buildCards(msg) {
  info = msg;
  const root = document.getElementById("cranes");
  root.textContent = "";
  const tpl = document.getElementById("crane-template");
  for (const c of msg.cranes) {
    const el = tpl.content.firstElementChild.cloneNode(true);
    el.id = "crane-" + c.name;
    $(el, ".crane-name").textContent = c.name + " crane";
    $(el, ".hook").id = "hook-" + c.name;
    const xWarn = 1000 * c.warning_fraction / 1.2, xOver = 1000 * c.overload_fraction / 1.2;
    for (const [sel, x] of [[".gauge-warn", xWarn], [".gauge-over", xOver]]) {
      $(el, sel).setAttribute("x1", x); $(el, sel).setAttribute("x2", x);
    }
    $(el, ".gauge-scale").textContent =
      `rated ${c.rated_capacity_t.toFixed(0)} t; warning ${(100 * c.warning_fraction).toFixed(0)} %, ` +
      `overload ${(100 * c.overload_fraction).toFixed(0)} %`;
    $(el, ".l-window").textContent = `last ${(msg.trend_window_s / 60).toFixed(0)} min`;
    for (const [sel, x, f] of [[".tick-warn", xWarn, c.warning_fraction],
                               [".tick-over", xOver, c.overload_fraction]]) {
      $(el, sel).style.left = `${x / 10}%`; $(el, sel).textContent = `${(100 * f).toFixed(0)} %`;
    }
    root.appendChild(el);
    cards[c.name] = {el: el, info: c, trend: []};
  }
}

function updateCrane(s) {
  const card = cards[s.name];
  if (!card) return;
  const el = card.el, c = card.info;
  if (s.trend_reset) card.trend = [];
  for (const p of s.trend) card.trend.push(p);
  if (card.trend.length) {
    const tEnd = card.trend[card.trend.length - 1][0];
    let i = 0;
    while (i < card.trend.length && card.trend[i][0] < tEnd - info.trend_window_s) i++;
    if (i) card.trend.splice(0, i);
  }
  el.classList.toggle("stale", s.stale);
  $(el, ".stale-badge").hidden = !s.stale;
  const hook = $(el, ".hook");
  // a stale number is not shown as if it were live: the big figure goes, the last value
  // stays below it with its age
  hook.textContent = s.stale ? "---" : fmt(s.hook_load_t, 2);
  hook.dataset.value = s.hook_load_t === undefined || s.stale ? "" : s.hook_load_t;
  $(el, ".sigma").textContent = s.hook_load_sigma_t === undefined ? "no estimate yet"
    : s.stale ? `last estimate ${fmt(s.hook_load_t, 2)} t, ${fmt(s.age_s, 1)} s ago`
    : `\u00b1 ${fmt(s.hook_load_sigma_t, 2)} t (1\u03c3)`;
  $(el, ".static").textContent = fmt(s.static_load_t, 1) + " t";
  $(el, ".daf").textContent = fmt(s.daf, 3);
  $(el, ".plc").textContent = fmt(s.plc_load_t, 1) + " t";
  $(el, ".cf").textContent = fmt(s.correction_factor, 4);
  const winch = $(el, ".winch");
  winch.textContent = s.winch_mode ? "winch " + s.winch_mode : "winch ?";
  winch.className = "badge winch " + (s.winch_mode || "");
  $(el, ".stuck").hidden = !s.sheaves_stuck;
  const share = s.capacity_share;
  const bar = $(el, ".gauge-bar");
  bar.setAttribute("width", share == null ? 0 : Math.max(0, Math.min(1.2, share)) / 1.2 * 1000);
  bar.setAttribute("class", "gauge-bar" + (share >= c.overload_fraction ? " over"
    : share >= c.warning_fraction ? " warn" : ""));
  $(el, ".share").textContent = share == null ? "" : `${(100 * share).toFixed(1)} % of rated capacity`;
  drawTrend($(el, "canvas"), card);
}

function drawTrend(canvas, card) {
  const w = canvas.clientWidth || 640, h = canvas.clientHeight || 180;
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  const g = canvas.getContext("2d");
  g.clearRect(0, 0, w, h);
  const pts = card.trend;
  if (pts.length < 2) return;
  const tEnd = pts[pts.length - 1][0], t0 = tEnd - info.trend_window_s;
  let lo = Infinity, hi = -Infinity;
  for (const [, y, s, p] of pts) {
    if (y !== null) { lo = Math.min(lo, y - (s || 0)); hi = Math.max(hi, y + (s || 0)); }
    if (p !== null) { lo = Math.min(lo, p); hi = Math.max(hi, p); }
  }
  if (!isFinite(lo)) return;
  const pad = Math.max((hi - lo) * 0.08, 1.0);
  lo -= pad; hi += pad;
  const left = 52, X = t => left + (t - t0) / (tEnd - t0) * (w - left - 4);
  const Y = v => h - 14 - (v - lo) / (hi - lo) * (h - 20);
  g.fillStyle = "#8a99a8"; g.font = "11px sans-serif";
  for (let k = 0; k <= 3; k++) {
    const v = lo + (hi - lo) * k / 3;
    g.fillText(v.toFixed(0), 2, Y(v) + 4);
    g.strokeStyle = "#263240"; g.beginPath(); g.moveTo(left, Y(v)); g.lineTo(w, Y(v)); g.stroke();
  }
  g.fillText(`-${(info.trend_window_s / 60).toFixed(0)} min`, left, h - 2);
  g.fillText("now", w - 26, h - 2);
  // the 1-sigma band around the estimate: upper edge forwards, lower edge back
  const band = pts.filter(p => p[1] !== null);
  if (band.length > 1) {
    g.fillStyle = "rgba(88,166,255,0.25)";
    g.beginPath();
    band.forEach(([t, y, s], i) => (i ? g.lineTo : g.moveTo).call(g, X(t), Y(y + (s || 0))));
    for (let i = band.length - 1; i >= 0; i--) {
      const [t, y, s] = band[i];
      g.lineTo(X(t), Y(y - (s || 0)));
    }
    g.closePath();
    g.fill();
  }
  // PLC-style reading, then the estimate on top
  for (const [idx, color] of [[3, "#f0883e"], [1, "#58a6ff"]]) {
    g.strokeStyle = color;
    g.lineWidth = 1.5;
    g.beginPath();
    let first = true;
    for (const p of pts) {
      if (p[idx] === null) continue;
      if (first) g.moveTo(X(p[0]), Y(p[idx])); else g.lineTo(X(p[0]), Y(p[idx]));
      first = false;
    }
    g.stroke();
  }
}

function updateAlarms(alarms) {
  const body = $(document, "#alarms tbody");
  body.textContent = "";
  for (const a of alarms) {
    const tr = document.createElement("tr");
    tr.dataset.code = a.code; tr.dataset.crane = a.crane;
    for (const [text, cls] of [[a.level_name, "lvl lvl-" + a.level], [a.crane], [a.code], [a.message],
                               [utc(a.since_s)], [utc(a.stamp_s)]]) {
      const td = document.createElement("td"); td.textContent = text; if (cls) td.className = cls;
      tr.appendChild(td);
    }
    body.appendChild(tr);
  }
  document.getElementById("no-alarms").hidden = alarms.length > 0;
}

function updateDiagnostics(diags, age) {
  const body = $(document, "#diagnostics tbody");
  body.textContent = "";
  for (const d of diags) {
    const tr = document.createElement("tr");
    for (const [text, cls] of [[d.level_name, "lvl lvl-" + d.level], [d.name], [d.message]]) {
      const td = document.createElement("td"); td.textContent = text; if (cls) td.className = cls;
      tr.appendChild(td);
    }
    body.appendChild(tr);
  }
  document.getElementById("no-diagnostics").hidden = diags.length > 0;
  document.getElementById("diag-age").textContent =
    age === null ? "" : `(last /diagnostics ${age.toFixed(1)} s ago)`;
}

function showBanner() {
  const banner = document.getElementById("stale-banner");
  let text = "";
  if (lastMessage && performance.now() - lastMessage > LOST_AFTER_MS) {
    text = "CONNECTION TO THE VIEW LOST: the values shown are not live";
  } else if (lastState && lastState.stale) {
    const parts = lastState.cranes.filter(c => c.stale).map(c => c.age_s === null
      ? `${c.name}: no estimate received yet`
      : `${c.name}: last estimate ${c.age_s.toFixed(1)} s ago`);
    text = "STALE: the estimator is not publishing (" + parts.join("; ") + "); the values shown are not live";
  }
  banner.textContent = text;
  banner.hidden = text === "";
  document.body.classList.toggle("is-stale", text !== "");
}

function onState(msg) {
  lastMessage = performance.now();
  lastState = msg;
  for (const s of msg.cranes) updateCrane(s);
  updateAlarms(msg.alarms);
  updateDiagnostics(msg.diagnostics, msg.diagnostics_age_s);
  const t = Math.max(...msg.cranes.map(c => c.stamp_s || 0));
  document.getElementById("clock").textContent = t ? "estimator time " + utc(t) : "";
  showBanner();
}

const source = new EventSource("/events");
source.addEventListener("info", ev => buildCards(JSON.parse(ev.data)));
source.onmessage = ev => { if (info) onState(JSON.parse(ev.data)); };
setInterval(showBanner, 250);
