// The live view: keeps the shown take's state from the ViewServer's WebSocket messages (see
// sinks/include/mocapseg/sinks/view_server.hpp) and redraws at most once per animation frame.
"use strict";

const WINDOW_SECONDS = 10;  // the scrolling curves
const FADE_MS = 3000;       // a retracted boundary fades to this over
const RETRACTED_OPACITY = 0.25;

// What a take's curves are when the server does not say: the paper's two CCFs.
const CCF_CURVES = { names: ["angle CCF", "distance CCF"], max: 180, threshold: null };

let state = emptyTake(null);
let drawQueued = false;

function emptyTake(take) {
  return {
    take: take ? take.take : null,
    fps: take ? take.fps : 120,
    parents: take ? take.parents : [],
    curves: take && take.curves ? take.curves : CCF_CURVES,  // {names, max, threshold}
    frame: -1,
    samples: [],  // [frame, first, second], frames increasing
    pose: [],
    latencyUs: null,
    latencyMaxUs: null,
    dropped: 0,
    viewDropped: 0,
    boundaries: new Map(),  // id -> {id, state, provisional, refined, pending, seq, retractedAt}
    ended: null,            // the "end" line
    sidecars: null,
    groundY: Infinity,
  };
}

// ---- messages ---------------------------------------------------------------------------------

function connect() {
  const socket = new WebSocket(`ws://${location.host}/ws`);
  socket.onopen = () => setStatus("connected", "connected");
  socket.onmessage = (message) => handle(JSON.parse(message.data));
  socket.onclose = () => {
    // The server lingers after a take, then exits: keep what is drawn, try again quietly.
    setStatus(state.ended ? "ended" : "disconnected",
              state.ended ? "take ended; server gone" : "disconnected; retrying");
    setTimeout(connect, 2000);
  };
}

function handle(message) {
  switch (message.type) {
    case "take": state = emptyTake(message); break;
    case "frames": onFrames(message); break;
    case "events": message.events.forEach(onEvent); break;
    case "provisional": case "refined": case "retracted": case "dropped": case "end":
      onEvent(message);
      break;
    case "sidecars": if (message.take === state.take) state.sidecars = message; break;
    default: return;
  }
  queueDraw();
}

function onFrames(message) {
  if (message.take !== state.take) return;
  const last = state.samples.length ? state.samples[state.samples.length - 1][0] : -1;
  for (const sample of message.curves) if (sample[0] > last) state.samples.push(sample);
  state.frame = Math.max(state.frame, message.frame);
  state.pose = message.pose;
  state.latencyUs = message.latency_us;
  state.latencyMaxUs = message.latency_max_us;
  state.dropped = Math.max(state.dropped, message.dropped);
  state.viewDropped = message.view_dropped;
}

function onEvent(event) {
  if (event.take !== state.take) return;  // a previous take's late events
  if (event.type === "end") { state.ended = event; return; }
  if (event.type === "dropped") { state.dropped = Math.max(state.dropped, event.frames); return; }
  if (!["provisional", "refined", "retracted"].includes(event.type)) return;
  const b = state.boundaries.get(event.id) || { id: event.id, seq: 0 };
  if (event.seq <= b.seq) return;
  b.seq = event.seq;
  b.state = event.type;
  b.pending = event.pending;
  if (event.type === "provisional") b.provisional = event.frame;
  if (event.type === "refined") b.refined = event.frame;
  if (event.type === "retracted") b.retractedAt = performance.now();
  state.boundaries.set(event.id, b);
}

// ---- helpers ----------------------------------------------------------------------------------

function setStatus(key, text) {
  const status = document.getElementById("status");
  status.dataset.state = key;
  status.textContent = text;
}

function queueDraw() {
  if (drawQueued) return;
  drawQueued = true;
  requestAnimationFrame(() => { drawQueued = false; draw(); });
}

function position(b) { return b.state === "refined" ? b.refined : b.provisional; }

function liveBoundaries() {
  return [...state.boundaries.values()].filter((b) => b.state !== "retracted")
    .sort((a, b) => position(a) - position(b));
}

/// The segmentation so far: the end line's once the take is over, else cut at refined boundaries.
function segments() {
  if (state.ended) return state.ended.segments;
  const cuts = liveBoundaries().filter((b) => b.state === "refined").map(position);
  const list = [];
  let start = 0;
  for (const cut of cuts) { list.push({ start, end: cut - 1 }); start = cut; }
  if (state.frame >= start) list.push({ start, end: state.frame });
  return list;
}

function timecode(frame) {
  const fps = Math.round(state.fps);
  const seconds = Math.floor(frame / fps);
  const pad = (n) => String(n).padStart(2, "0");
  return `${pad(Math.floor(seconds / 3600))}:${pad(Math.floor(seconds / 60) % 60)}:` +
         `${pad(seconds % 60)}:${pad(frame % fps)}`;
}

function seconds(frames) { return (frames / state.fps).toFixed(2); }

/// The curves' keys: their names from the take (one curve for a score, two for the CCFs).
function drawLegend() {
  const names = state.curves.names;
  text("key-first", names[0] || "");
  text("key-second", names[1] || "");
  document.getElementById("key-second").hidden = names.length < 2;
  document.getElementById("key-threshold").hidden =
    state.curves.threshold === null || state.curves.threshold === undefined;
  document.getElementById("curves").setAttribute("aria-label", names.join(" and "));
}

function text(id, value) {
  const element = document.getElementById(id);
  if (element.textContent !== value) element.textContent = value;
}

// ---- drawing ----------------------------------------------------------------------------------

function draw() {
  const frames = state.ended ? state.ended.frames : state.frame + 1;
  text("take", state.take === null ? "no take yet" : state.take);
  text("frame", state.frame < 0 ? "-" : String(state.frame));
  text("timecode", state.frame < 0 ? "-" : timecode(state.frame));
  const all = segments();
  const current = all.length ? all[all.length - 1] : null;
  text("segment", current ? `#${all.length - 1}, ${seconds(current.end - current.start + 1)} s`
                          : "-");
  text("segment-start", current ? `from ${current.start}` : "");
  text("latency", state.latencyUs === null ? "-" :
       `${state.latencyUs.toFixed(0)} \u00b5s (${state.latencyMaxUs.toFixed(0)})`);
  text("dropped", state.viewDropped ? `${state.dropped} (view ${state.viewDropped})`
                                    : String(state.dropped));
  text("boundary-count", String(liveBoundaries().length));
  if (state.ended) setStatus("ended", "take ended");

  const live = [Math.max(0, frames - WINDOW_SECONDS * state.fps),
                Math.max(frames, WINDOW_SECONDS * state.fps)];
  const range = state.ended ? [0, Math.max(frames - 1, 1)] : live;
  text("curves-caption", state.ended ? `whole take: ${frames} frames, ${all.length} segments`
                                     : `last ${WINDOW_SECONDS} s`);
  drawLegend();
  plot(document.getElementById("curves"), range, { axis: true, labels: true });
  plot(document.getElementById("overview"), [0, Math.max(frames - 1, 1)], { segments: true });
  text("overview-caption", frames > 0 ? `${frames} frames, ${seconds(frames)} s` : "");
  drawPose(document.getElementById("pose"));
  drawBoundaryList();
  drawResult(all);
}

/// One plot of the frames in `range`: regions, curves, boundaries; its elements carry data-*
/// attributes, so a test reads the page's state from the DOM, not from pixels.
function plot(svg, range, options) {
  const width = svg.clientWidth || 800, height = svg.clientHeight || 200;
  const bottom = height - (options.axis ? 18 : 4), band = 6;
  const span = Math.max(range[1] - range[0], 1);
  const x = (frame) => ((frame - range[0]) / span) * width;
  const top = state.curves.max;
  const clipped = (value) => Math.min(Math.max(value, 0), top);  // a score peak may pass the top
  const y = (value) => bottom - band - 4 - (clipped(value) / top) * (bottom - band - 16);
  const parts = [];

  if (options.segments) {
    segments().forEach((s, i) => {
      parts.push(`<rect class="${i % 2 ? "segment-b" : "segment-a"}" x="${x(s.start)}" y="0" ` +
                 `width="${Math.max(x(s.end + 1) - x(s.start), 0)}" height="${bottom}"/>`);
      if (x(s.end + 1) - x(s.start) > 24)
        parts.push(`<text class="axis" x="${x(s.start) + 3}" y="12">${i}</text>`);
    });
  }
  const undecided = liveBoundaries().filter((b) => b.state === "provisional");
  for (const b of undecided) {
    parts.push(`<rect class="pending" data-id="${b.id}" x="${x(b.pending[0])}" y="0" ` +
               `width="${Math.max(x(b.pending[1] + 1) - x(b.pending[0]), 1)}" ` +
               `height="${bottom}"/>`);
  }
  // Confidence regions: what lies between the pending regions of undecided boundaries.
  let from = 0;
  const last = state.frame;
  for (const b of undecided.concat([{ pending: [last + 1, last + 1] }])) {
    if (b.pending[0] > from)
      parts.push(`<rect class="confidence" x="${x(from)}" y="${bottom - band}" ` +
                 `width="${x(Math.min(b.pending[0], last + 1)) - x(from)}" height="${band}"/>`);
    from = Math.max(from, b.pending[1] + 1);
  }
  if (options.axis) {
    for (const value of [0, top / 2, top])
      parts.push(`<line class="grid" x1="0" x2="${width}" y1="${y(value)}" y2="${y(value)}"/>`);
    const threshold = state.curves.threshold;
    if (threshold !== null && threshold !== undefined)
      parts.push(`<line class="threshold" x1="0" x2="${width}" y1="${y(threshold)}" ` +
                 `y2="${y(threshold)}"/>`);
    const step = Math.max(1, Math.ceil(span / state.fps / 10)) * state.fps;
    for (let f = Math.ceil(range[0] / step) * step; f <= range[1]; f += step)
      parts.push(`<text class="axis" x="${x(f) + 2}" y="${height - 4}">${f / state.fps} s</text>`);
  }
  state.curves.names.forEach((name, i) =>
    parts.push(curve(range, x, y, i + 1, i === 0 ? "first" : "second", width)));
  if (!state.ended && state.frame >= 0)
    parts.push(`<line class="now" x1="${x(state.frame)}" x2="${x(state.frame)}" y1="0" ` +
               `y2="${bottom}"/>`);
  const now = performance.now();
  for (const b of state.boundaries.values()) {
    const at = x(position(b));
    if (at < 0 || at > width) continue;
    const opacity = b.state === "retracted"
      ? Math.max(RETRACTED_OPACITY, 1 - (now - b.retractedAt) / FADE_MS) : 1;
    if (b.state === "refined" && b.provisional !== undefined && b.provisional !== b.refined)
      parts.push(`<line class="boundary ghost" x1="${x(b.provisional)}" x2="${x(b.provisional)}" ` +
                 `y1="0" y2="${bottom}"/>`);
    parts.push(`<line class="boundary ${b.state}" data-id="${b.id}" data-state="${b.state}" ` +
               `data-frame="${position(b)}" x1="${at}" x2="${at}" y1="0" y2="${bottom}" ` +
               `opacity="${opacity}"/>`);
    if (options.labels)
      parts.push(`<text class="boundary ${b.state}" x="${at + 3}" y="12" opacity="${opacity}">` +
                 `#${b.id}</text>`);
  }
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  svg.innerHTML = parts.join("");
  // Keep fading retracted boundaries moving without new messages.
  if ([...state.boundaries.values()].some((b) => b.state === "retracted" &&
                                                 now - b.retractedAt < FADE_MS)) queueDraw();
}

/// The curve's samples in `range`, at most about one per pixel.
function curve(range, x, y, column, name, width) {
  const inside = state.samples.filter((s) => s[0] >= range[0] && s[0] <= range[1]);
  const stride = Math.max(1, Math.floor(inside.length / width));
  const points = [];
  for (let i = 0; i < inside.length; i += stride)
    points.push(`${x(inside[i][0]).toFixed(1)},${y(inside[i][column]).toFixed(1)}`);
  return `<polyline class="curve ${name}" points="${points.join(" ")}"/>`;
}

/// The stick figure, seen from the front and a little to the side, following the root.
function drawPose(svg) {
  const pose = state.pose, count = pose.length / 3;
  if (!count) { svg.innerHTML = ""; return; }
  const turn = 0.5, cos = Math.cos(turn), sin = Math.sin(turn);
  const rootX = pose[0], rootZ = pose[2];
  const px = (i) => (pose[3 * i] - rootX) * cos - (pose[3 * i + 2] - rootZ) * sin;
  const py = (i) => -pose[3 * i + 1];
  for (let i = 0; i < count; ++i) state.groundY = Math.min(state.groundY, pose[3 * i + 1]);
  const ground = -state.groundY, top = ground - 2.1;
  svg.setAttribute("viewBox", `-1.1 ${top} 2.2 2.3`);
  const parts = [`<line class="ground" x1="-1.1" x2="1.1" y1="${ground}" y2="${ground}"/>`];
  for (let i = 1; i < count && i < state.parents.length; ++i) {
    const p = Math.max(state.parents[i], 0);
    parts.push(`<line class="bone" x1="${px(p)}" y1="${py(p)}" x2="${px(i)}" y2="${py(i)}"/>`);
  }
  parts.push(`<circle class="joint" cx="${px(0)}" cy="${py(0)}" r="0.04"/>`);
  svg.innerHTML = parts.join("");
}

function drawBoundaryList() {
  const list = document.getElementById("boundaries");
  const items = [...state.boundaries.values()].sort((a, b) => a.id - b.id).map((b) => {
    const where = b.state === "refined" ? `frame ${b.refined} (provisional ${b.provisional})`
                                        : `frame ${b.provisional}`;
    return `<li data-id="${b.id}" data-state="${b.state}" data-frame="${position(b)}">` +
           `#${b.id} ${b.state} ${where}, ${seconds(position(b))} s</li>`;
  });
  const html = items.join("");
  if (list.innerHTML !== html) list.innerHTML = html;
}

function drawResult(all) {
  const result = document.getElementById("result");
  result.hidden = !state.ended;
  if (!state.ended) return;
  text("result-caption", `${all.length} segments, ${state.ended.frames} frames`);
  const body = document.querySelector("#segments tbody");
  const rows = all.map((s, i) => `<tr data-segment="${i}"><td>${i}</td><td>${s.start}</td>` +
    `<td>${s.end}</td><td>${s.end - s.start + 1}</td>` +
    `<td>${seconds(s.end - s.start + 1)}</td></tr>`);
  if (body.children.length !== rows.length) body.innerHTML = rows.join("");
  for (const [id, key] of [["download-json", "json"], ["download-csv", "csv"]]) {
    const link = document.getElementById(id);
    if (state.sidecars) link.href = state.sidecars[key];
    link.hidden = !state.sidecars;
  }
}

window.addEventListener("resize", queueDraw);
connect();
