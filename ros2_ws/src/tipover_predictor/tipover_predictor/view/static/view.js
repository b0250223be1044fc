// tipover operator view: draws the server's snapshots (/events) and decides STALE itself too.
//
// STALE wins whenever any of these holds, so a stopped predictor, server or link never leaves
// a level other than STALE on the screen:
//   - the event stream is not open (server gone, network lost);
//   - no event for more than stale_after_s (page clock), or no new margin (margin_seq
//     unchanged) for more than stale_after_s (page clock);
//   - the server's own reasons (snapshot.stale: no margin, margin too old on the server's
//     clock, or the predictor's level is STALE).
"use strict";

const view = {
  config: null, // /config.json: machine lengths [m], level names, stale_after_s [s]
  snap: null, // the latest snapshot
  connected: false,
  lastEventAt: -Infinity, // page clock [ms] of the latest event
  lastSeq: null, // margin_seq of the latest snapshot
  lastNewMarginAt: -Infinity, // page clock [ms] when margin_seq last changed
};

const $ = (id) => document.getElementById(id);

function fixed(x, digits) {
  return x === null || x === undefined ? "\u2013" : x.toFixed(digits);
}

function timeText(t, horizon) {
  // t [s]: null means +inf, none predicted within the horizon; 0 means now.
  if (t === null) return `none in ${fixed(horizon, 1)} s`;
  if (t === 0) return "now";
  return `${fixed(t, 2)} s`;
}

function stampS(header) {
  return header.stamp.sec + header.stamp.nanosec * 1e-9;
}

function staleReasons(now) {
  const limit = view.config.stale_after_s;
  const reasons = [];
  if (!view.connected) reasons.push("stream to the view server lost");
  if (view.snap === null) return reasons.length ? reasons : ["no data from the view server yet"];
  const eventAge = (now - view.lastEventAt) / 1000;
  if (eventAge > limit) reasons.push(`no update from the view server for ${fixed(eventAge, 1)} s`);
  const marginAge = (now - view.lastNewMarginAt) / 1000;
  if (view.snap.margin !== null && marginAge > limit) {
    reasons.push(`no new margin for ${fixed(marginAge, 1)} s (page clock)`);
  }
  return reasons.concat(view.snap.stale);
}

function points(list) {
  return list.map((p) => `${p[0]},${p[1]}`).join(" ");
}

function setLine(el, a, b) {
  el.setAttribute("x1", a[0]); el.setAttribute("y1", a[1]);
  el.setAttribute("x2", b[0]); el.setAttribute("y2", b[1]);
}

function drawSide(side, showGhost) {
  $("machine").style.display = side ? "" : "none";
  $("ghost").style.display = side && side.ghost && showGhost ? "" : "none";
  if (!side) return;
  $("base").setAttribute("points", points(side.base));
  $("arm").setAttribute("points", points(side.arm));
  $("grapple").setAttribute("cx", side.grapple[0]);
  $("grapple").setAttribute("cy", side.grapple[1]);
  setLine($("rear-spring"), side.base[0], [side.base[0][0], 0]);
  setLine($("front-spring"), side.base[1], [side.base[1][0], 0]);
  if (side.ghost) {
    $("ghost-base").setAttribute("points", points(side.ghost.base));
    $("ghost-arm").setAttribute("points", points(side.ghost.arm));
  }
}

function render() {
  if (view.config === null) return;
  const now = performance.now();
  const why = staleReasons(now);
  const snap = view.snap;
  const m = snap ? snap.margin : null;
  const stale = why.length > 0 || m === null;
  const level = stale ? "STALE" : view.config.levels[m.level];
  document.body.dataset.level = level;
  document.body.classList.toggle("stale", stale);
  document.body.dataset.stamp = m ? m.stamp_ns : "";
  document.body.dataset.minMargin = m ? String(m.predicted_min_margin) : "";
  $("level").textContent = level;
  if (stale) {
    $("reason").textContent = why.join("\n");
  } else {
    // The alert's reason is that of the cycle that set the level, which may be older than
    // the margin on screen: say how much older.
    const a = snap.alert;
    const ago = a ? stampS(m.header) - stampS(a.header) : 0;
    $("reason").textContent = a && a.level === m.level
      ? a.reason + (ago >= 0.05 ? ` (${fixed(ago, 1)} s ago)` : "") : "";
  }
  if (m !== null) {
    $("t-liftoff").textContent = timeText(m.time_to_liftoff, m.horizon);
    $("t-liftoff-note").textContent = m.time_to_liftoff_spread
      ? `spread ${fixed(m.time_to_liftoff_spread, 2)} s over the payload hypotheses` : "";
    $("t-noreturn").textContent = timeText(m.time_to_no_return, m.horizon);
    $("min-margin").textContent = fixed(m.predicted_min_margin, 2);
    $("min-margin-note").textContent =
      `spread ${fixed(m.predicted_min_margin_spread, 2)} over the payload hypotheses`;
    for (const edge of ["front", "rear"]) {
      const f = m[`moment_margin_${edge}_fraction`];
      $(`${edge}-frac`).textContent = fixed(f, 2);
      $(`${edge}-bar`).style.width = `${Math.max(0, Math.min(1, f ?? 0)) * 100}%`;
    }
    $("payload").textContent =
      `${fixed(m.payload_mass, 0)} \u00b1 ${fixed(m.payload_mass_std, 0)} kg`;
    const peak = m.predicted_peak_pitch;
    $("peak-pitch").textContent =
      peak === null || stale ? "" : `${fixed((peak * 180) / Math.PI, 1)}\u00b0`;
  }
  drawSide(snap ? snap.side_view : null, !stale);
  const age = snap && snap.margin_age_s !== null ? `${fixed(snap.margin_age_s, 2)} s` : "\u2013";
  $("status").textContent =
    `namespace ${view.config.namespace} \u00b7 stream ${view.connected ? "open" : "closed"}` +
    ` \u00b7 last margin ${age} old (server clock)` +
    (m ? ` \u00b7 stamp ${(Number(m.stamp_ns) / 1e9).toFixed(3)} s` : "");
}

function layout() {
  // World window [m] from the machine's lengths: the base, the arm at full reach, the ground.
  const k = view.config.machine;
  const reach = k.boom_length + k.stick_length;
  const x0 = -1.5, x1 = k.rear_offset + reach + 1.0;
  const y0 = -0.8, y1 = k.natural_length + k.pivot_height + reach * 0.85;
  $("side").setAttribute("viewBox", `${x0} ${-y1} ${x1 - x0} ${y1 - y0}`);
  setLine($("ground"), [x0, 0], [x1, 0]);
}

function connect() {
  const source = new EventSource("events");
  source.onopen = () => { view.connected = true; render(); };
  source.onerror = () => { view.connected = false; render(); }; // the browser retries
  source.onmessage = (event) => {
    const snap = JSON.parse(event.data);
    const now = performance.now();
    view.lastEventAt = now;
    if (snap.margin_seq !== view.lastSeq) {
      view.lastSeq = snap.margin_seq;
      if (snap.margin !== null) view.lastNewMarginAt = now;
    }
    view.connected = true;
    view.snap = snap;
    render();
  };
}

async function start() {
  view.config = await (await fetch("config.json")).json();
  layout();
  render();
  connect();
  setInterval(render, 100); // the page clock's rules apply between events too
}

start().catch((err) => {
  $("reason").textContent = `cannot start the view: ${err}`;
});
