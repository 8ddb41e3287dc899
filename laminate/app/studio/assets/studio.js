// The studio page: follows the server's updates (server-sent events), draws the panels from
// /api/state, loads the 3-D scene from /api/scene into meshcat's viewer and poses it here from
// each joint's frame (M0 · Rot(axis, q)). window.studio holds what the tests and bench read:
// the version shown and, per update, when it landed (epoch ms).
"use strict";

const studio = window.studio = {
  version: -1, sha: null, state: null, viewer: null, joints: [], q: [], hidden: new Set(),
  updates: [], frames: null, fps: 30, playing: null, playedFrames: 0, svgBox: null,
};
const $ = (id) => document.getElementById(id);
const el = (tag, attrs = {}, text = "") => {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (text) node.textContent = text;
  return node;
};
const fmt = (x, digits = 3) => (x === null || x === undefined ? "–" : typeof x === "number" ? x.toPrecision(digits) : String(x));

// --- 3-D model ---------------------------------------------------------------------------------

function rotation(axis, angle) {  // Rodrigues: the rotation by angle (rad) about the unit axis
  const [x, y, z] = axis, c = Math.cos(angle), s = Math.sin(angle), t = 1 - c;
  return [[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
          [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
          [t * x * z - s * y, t * y * z + s * x, t * z * z + c]];
}

function jointMatrix(joint, q) {  // M0 · Rot(axis, q), column-major (three.js, meshcat)
  const r = rotation(joint.axis, q), m = joint.m0, out = new Float32Array(16);
  for (let i = 0; i < 4; i++) {
    for (let j = 0; j < 4; j++) {
      let v = j === 3 ? m[i][3] : 0;
      for (let k = 0; k < 3; k++) v += m[i][k] * (j === 3 ? 0 : r[k][j]);
      out[j * 4 + i] = v;
    }
  }
  return out;
}

function pose(q) {
  studio.q = q.slice();
  for (const joint of studio.joints) {
    studio.viewer.handle_command({type: "set_transform", path: joint.path, matrix: jointMatrix(joint, q[joint.q_index])});
  }
  if (studio.viewer.set_dirty) studio.viewer.set_dirty();
  studio.joints.forEach((joint, k) => {
    const slider = $("slider-" + k), deg = q[joint.q_index] * 180 / Math.PI;
    if (slider) { slider.value = deg; $("slider-value-" + k).textContent = deg.toFixed(1) + "°"; }
  });
}

async function loadScene() {
  const bytes = new Uint8Array(await (await fetch("/api/scene")).arrayBuffer());
  studio.viewer.handle_command({type: "delete", path: "/meshcat/laminate"});
  const view = new DataView(bytes.buffer);
  for (let at = 0; at < bytes.length;) {
    const n = view.getUint32(at);
    studio.viewer.handle_command_bytearray(bytes.slice(at + 4, at + 4 + n));
    at += 4 + n;
  }
}

function drawSliders(joints) {
  const box = $("sliders");
  box.replaceChildren();
  joints.forEach((joint, k) => {
    const slider = el("input", {type: "range", id: "slider-" + k, "data-joint": joint.name, min: joint.lower_deg.toFixed(2),
                                max: joint.upper_deg.toFixed(2), step: "0.1", value: "0"});
    slider.addEventListener("input", () => {
      stop();
      const q = studio.q.slice();
      q[joint.q_index] = Number(slider.value) * Math.PI / 180;
      pose(q);
    });
    box.append(el("label", {for: "slider-" + k}, `${joint.name} (${joint.lower_deg.toFixed(0)}…${joint.upper_deg.toFixed(0)}°)`),
               slider, el("span", {id: "slider-value-" + k}, "0.0°"));
  });
}

function play(frames, fps) {
  stop();
  const start = performance.now();
  const step = () => {
    const i = Math.floor((performance.now() - start) / 1000 * fps) % frames.length;
    pose(frames[i]);
    studio.playedFrames += 1;
    $("frame").textContent = `frame ${i + 1} / ${frames.length}`;
    studio.playing = requestAnimationFrame(step);
  };
  studio.playing = requestAnimationFrame(step);
}

function stop() {
  if (studio.playing !== null) cancelAnimationFrame(studio.playing);
  studio.playing = null;
}

// --- the laminate and its rules ----------------------------------------------------------------

function zoomTo(box) {
  const svg = $("preview").querySelector("svg"), pad = Math.max(120, 2 * Math.max(box.width, box.height));
  svg.setAttribute("viewBox", `${box.x - pad} ${box.y - pad} ${box.width + 2 * pad} ${box.height + 2 * pad}`);
}

function drawPreview(preview) {
  $("preview").innerHTML = preview.svg.replace(/^<\?xml[^>]*>\s*/, "");
  const svg = $("preview").querySelector("svg");
  studio.svgBox = svg.getAttribute("viewBox");
  svg.removeAttribute("width");
  svg.removeAttribute("height");
  const polygons = svg.querySelectorAll("g#DRC polygon");
  polygons.forEach((polygon, i) => {
    const marker = preview.markers[i];
    if (!marker) return;
    const text = `${marker.rule}: ${marker.message}`;
    polygon.setAttribute("data-rule", marker.rule);
    polygon.setAttribute("class", "marker");
    polygon.append(Object.assign(document.createElementNS("http://www.w3.org/2000/svg", "title"), {textContent: text}));
    polygon.addEventListener("mouseenter", () => { $("marker-info").textContent = text; });
    polygon.addEventListener("click", () => zoomTo(polygon.getBBox()));
  });
  drawLayers(preview.layers);
  showMarkers();
}

function drawLayers(layers) {
  const box = $("layers");
  box.replaceChildren();
  for (const face of ["top", "core", "bottom"]) {
    const here = layers.filter((layer) => layer.face === face);
    if (!here.length) continue;
    box.append(el("span", {class: "face"}, face === "core" ? "core / through" : face + " face"));
    for (const layer of here) {
      const input = el("input", {type: "checkbox", "data-group": layer.group});
      input.checked = !studio.hidden.has(layer.group);
      input.addEventListener("change", () => {
        if (input.checked) studio.hidden.delete(layer.group); else studio.hidden.add(layer.group);
        applyLayers();
      });
      const label = el("label", {title: `${layer.layer} / ${layer.process} (${face})`});
      const swatch = el("span", {class: "swatch"});
      swatch.style.background = layer.colour;
      label.append(input, swatch, ` ${layer.layer} / ${layer.process}`);
      box.append(label);
    }
  }
  applyLayers();
}

function applyLayers() {
  for (const group of $("preview").querySelectorAll("svg > g[id]")) {
    if (group.id.startsWith("DRC")) continue;
    group.style.display = studio.hidden.has(group.id) ? "none" : "";
  }
}

function showMarkers() {
  const on = $("show-markers").checked;
  for (const group of $("preview").querySelectorAll("svg > g[id^='DRC']")) group.style.display = on ? "" : "none";
}

function drawRules(rules) {
  const body = $("rules").querySelector("tbody");
  body.replaceChildren();
  for (const rule of rules) {
    const row = el("tr", {class: rule.status, "data-rule": rule.rule});
    const text = `${rule.where}${rule.message ? ": " + rule.message : ""}`;
    row.append(el("td", {}, rule.rule), el("td", {class: "status-" + rule.status}, rule.status), el("td", {}, fmt(rule.value)),
               el("td", {}, fmt(rule.limit)), el("td", {}, rule.markers ? String(rule.markers) : ""),
               el("td", {class: "message", title: text}, text));
    if (rule.markers) {
      row.addEventListener("click", () => {
        const marker = $("preview").querySelector(`g#DRC polygon[data-rule="${rule.rule}"]`);
        if (marker) zoomTo(marker.getBBox());
      });
    }
    body.append(row);
  }
}

function torqueCell(blocked, peak, at) {
  const sides = blocked.top === blocked.bottom && peak.top === peak.bottom ? [["", "top"]] : [["+ ", "top"], ["− ", "bottom"]];
  return sides.map(([sign, side]) => `${sign}${fmt(blocked[side])} / ${fmt(peak[side])} (${fmt(at[side], 2)}°)`).join("\n");
}

function drawJoints(joints) {
  const first = joints[0];
  const pumps = first && first.torque_pressure !== "rating" ? `@ ${fmt(first.torque_pressure_kpa)} kPa, the pumps' largest sustained pressure` : null;
  $("joints").querySelector("thead").innerHTML = "";
  const head = el("tr");
  for (const text of ["joint", "θ min", "θ max", "c0 / c1 N m/(rad psi)",
                      "torque N mm, blocked / peak " + (pumps ? "@ pumps' sustained pressure" : "@ rating"),
                      "torque N mm, blocked / peak @ rated pressure"]) head.append(el("th", {}, text));
  $("joints").querySelector("thead").append(head);
  const body = $("joints").querySelector("tbody");
  body.replaceChildren();
  for (const j of joints) {
    const row = el("tr", {"data-joint": j.name});
    row.append(el("td", {}, j.name), el("td", {}, `${j.theta_min_deg.toFixed(1)}° (${j.binding_min.replace("_", " ")})`),
               el("td", {}, `${j.theta_max_deg.toFixed(1)}° (${j.binding_max.replace("_", " ")})`),
               el("td", {}, `${fmt(j.c0)} / ${fmt(j.c1)}`),
               el("td", {}, torqueCell(j.blocked_torque_nmm, j.peak_torque_nmm, j.peak_torque_at_deg) + `\n@ ${fmt(j.torque_pressure_kpa)} kPa`),
               el("td", {}, torqueCell(j.blocked_torque_at_rating_nmm, j.peak_torque_at_rating_nmm, j.peak_torque_at_deg) +
                  `\n@ ${fmt(j.rated_pressure_kpa)} kPa rating`));
    body.append(row);
  }
  $("joints-note").textContent = (pumps ? `First torques ${pumps}; ` : "") +
    "then at each joint's rated pressure. Peak torque at the angle in brackets; + top pouch, − bottom pouch.";
}

// --- updates ---------------------------------------------------------------------------------

function drawFailure(failure) {
  $("banner").hidden = !failure;
  if (!failure) return;
  $("banner-stage").textContent = failure.stage === "load" ? "load" : "lay out";
  const list = $("problems");
  list.replaceChildren();
  for (const p of failure.problems) {
    const item = el("li", {}, p.text);
    if (p.fix) item.append(el("span", {class: "fix"}, "fix: " + p.fix));
    list.append(item);
  }
  $("failing").innerHTML = failure.svg ? failure.svg.replace(/^<\?xml[^>]*>\s*/, "") : "";
}

function drawView(view, version) {
  $("title").textContent = `${view.design} — laminate studio`;
  document.title = `${view.design} - laminate studio`;
  if (document.body.classList.contains("mode-studio")) {
    drawPreview(view.preview);
    drawRules(view.rules);
    drawJoints(view.joints);
    $("torques").src = `/files/joints.svg?v=${version}`;
    $("workspace").src = `/files/workspace.png?v=${version}`;
  }
  stop();
  studio.frames = null;
  $("play").disabled = true;
}

async function drawModel(entry) {  // after the rest of the page is shown: the scene is made on request
  const joints = await (await fetch("/api/pose")).json();
  await loadScene();
  studio.joints = joints;
  drawSliders(joints);
  pose(new Array(joints.length).fill(0));
  entry.scene_landed_ms = performance.timeOrigin + performance.now();
}

async function update(version) {
  if (version <= studio.version) return;
  const state = await (await fetch("/api/state")).json();
  if (state.version <= studio.version) return;
  document.body.className = "mode-" + state.mode;
  const redraw = state.view && state.view.content_sha256 + state.version !== studio.sha && (!state.failure || studio.sha === null);
  const first = studio.sha === null;
  if (redraw) {
    drawView(state.view, state.version);
    studio.sha = state.view.content_sha256 + state.version;
  }
  drawFailure(state.failure);
  $("build").disabled = !state.can_build;
  studio.state = state;
  const landed = performance.timeOrigin + performance.now();
  const entry = {version: state.version, landed_ms: landed, built_at_ms: state.updated_at * 1000, failed: !!state.failure};
  studio.updates.push(entry);
  if (redraw) {
    await drawModel(entry);
    if (first && state.mode === "view") sweep();
  }
  studio.version = state.version;
  document.body.dataset.version = String(state.version);
  $("status").textContent = `update ${state.version} shown ${new Date(landed).toLocaleTimeString()}` +
    (state.failure ? " (design fails: last good view kept)" : "");
}

let chain = Promise.resolve();
function follow() {
  const events = new EventSource("/api/events");
  events.onmessage = (event) => { const v = Number(event.data); chain = chain.then(() => update(v)).catch(console.error); };
  events.onerror = () => { $("status").textContent = "server not reachable: retrying…"; };
}

// --- actions ---------------------------------------------------------------------------------

async function post(url, body) {
  const response = await fetch(url, {method: "POST", headers: {"content-type": "application/json"}, body: JSON.stringify(body)});
  return [response.ok, await response.json()];
}

function drawMetrics(result) {
  const body = $("metrics").querySelector("tbody");
  body.replaceChildren();
  for (const [key, value] of Object.entries(result.metrics)) {
    if (value === null) continue;
    const text = typeof value === "object"
      ? Object.entries(value).map(([k, v]) => `${k} ${Array.isArray(v) ? v.map((x) => fmt(x)).join(", ") : fmt(v)}`).join("; ")
      : fmt(value, 4);
    const row = el("tr", {"data-metric": key});
    row.append(el("td", {}, key), el("td", {}, text));
    body.append(row);
  }
  $("sim-plots").replaceChildren(...result.plots.map((name) => el("img", {src: `/files/${name}?t=${Date.now()}`, alt: name})));
}

async function simulate(event) {
  event.preventDefault();
  const form = new FormData($("simulate"));
  const options = {task: form.get("task"), controller: form.get("controller"), duration_s: Number(form.get("duration_s")),
                   gravity: form.get("gravity") === "on"};
  $("sim-status").textContent = "running…";
  $("run").disabled = true;
  try {
    const [ok, result] = await post("/api/simulate", options);
    if (!ok) { $("sim-status").textContent = "error: " + result.error; return; }
    drawMetrics(result);
    studio.frames = result.frames_rad;
    studio.fps = result.fps;
    $("play").disabled = false;
    $("sim-status").textContent = `simulated ${result.duration_s} s of ${result.task} (${result.controller}); ${result.frames_rad.length} frames`;
    play(studio.frames, studio.fps);
  } finally {
    $("run").disabled = false;
  }
}

async function build() {
  $("build-result").textContent = "building…";
  const [ok, result] = await post("/api/build", {});
  $("build-result").textContent = ok ? "built into " + result.folder : "not built: " + result.error;
}

async function sweep() {
  const result = await (await fetch("/api/sweep")).json();
  play(result.frames_rad, result.fps);
}

function start() {
  const pane = $("meshcat-pane");
  studio.viewer = new MeshCat.Viewer(pane);
  // meshcat sizes its picture to the window's height; here it is one panel of the page
  const size = studio.viewer.set_3d_pane_size.bind(studio.viewer);
  studio.viewer.set_3d_pane_size = (w, h) => size(w === undefined ? pane.offsetWidth : w, h === undefined ? pane.offsetHeight : h);
  studio.viewer.set_3d_pane_size();
  $("show-markers").addEventListener("change", showMarkers);
  $("reset-zoom").addEventListener("click", () => $("preview").querySelector("svg").setAttribute("viewBox", studio.svgBox));
  $("simulate").addEventListener("submit", simulate);
  $("play").addEventListener("click", () => studio.frames && play(studio.frames, studio.fps));
  $("stop").addEventListener("click", stop);
  $("rest").addEventListener("click", () => { stop(); pose(new Array(studio.joints.length).fill(0)); });
  $("sweep").addEventListener("click", sweep);
  $("build").addEventListener("click", build);
  follow();
}

start();
