// The run viewer (sim/view/html.py): draws one run from the JSON in #run-data and plays it back.
// No request leaves the page (its CSP forbids them); the floor is a data: URL.
"use strict";
window.addEventListener("error", function (e) {
  document.getElementById("errors").textContent += "error: " + e.message + "\n";
});
(function () {
  const D = JSON.parse(document.getElementById("run-data").textContent);
  const N = D.t.length;
  const $ = (id) => document.getElementById(id);
  const floor = $("floor"), chart = $("chart");

  // world -> floor canvas: the view (the painted track and the path), to scale, the canvas cropped to it
  const [x0, x1, y0, y1] = D.view;
  const [ex0, ex1, ey0, ey1] = D.extent;
  const scale = Math.min(640 / (x1 - x0), 560 / (y1 - y0));
  floor.width = Math.round((x1 - x0) * scale);
  floor.height = Math.round((y1 - y0) * scale);
  const px = (x) => (x - x0) * scale, py = (y) => floor.height - (y - y0) * scale;

  const bgFloor = document.createElement("canvas");
  bgFloor.width = floor.width; bgFloor.height = floor.height;
  const bgChart = document.createElement("canvas");
  bgChart.width = chart.width; bgChart.height = chart.height;

  function drawTrail(g) {
    // twice: a dark casing under every state's colour, so that a red state shows on a red corner
    for (const pass of ["casing", "colour"]) {
      g.lineWidth = pass === "casing" ? 3.6 : 1.6;
      g.lineJoin = "round";
      let i = 0;
      while (i < N - 1) {  // one polyline per run of ticks in the same state
        const s = D.state[i];
        g.strokeStyle = pass === "casing" ? "rgba(0,0,0,0.5)" : D.states[s].colour;
        g.beginPath();
        g.moveTo(px(D.x[i]), py(D.y[i]));
        let j = i + 1;
        while (j < N && D.state[j - 1] === s) { g.lineTo(px(D.x[j]), py(D.y[j])); j++; }
        g.stroke();
        i = j - 1;
        if (j >= N) break;
      }
    }
    g.strokeStyle = "#c00"; g.lineWidth = 2.5;
    for (const lap of D.laps) for (const b of lap.bad) {
      const cx = px(b.x !== undefined ? b.x : D.x[b.tick]), cy = py(b.y !== undefined ? b.y : D.y[b.tick]);
      g.beginPath(); g.moveTo(cx - 6, cy - 6); g.lineTo(cx + 6, cy + 6);
      g.moveTo(cx + 6, cy - 6); g.lineTo(cx - 6, cy + 6); g.stroke();
    }
  }

  function scaleBar(g) {  // a bar of a round length, about a fifth of the view
    const want = (x1 - x0) / 5, pow = Math.pow(10, Math.floor(Math.log10(want)));
    const len = [1, 2, 5, 10].map((k) => k * pow).filter((l) => l <= want).pop() || pow;
    const bx = 12, by = floor.height - 14, w = len * scale;
    g.fillStyle = "rgba(255,255,255,0.8)"; g.fillRect(bx - 6, by - 16, w + 12, 24);
    g.strokeStyle = "#000"; g.lineWidth = 2;
    g.beginPath(); g.moveTo(bx, by - 4); g.lineTo(bx, by); g.lineTo(bx + w, by); g.lineTo(bx + w, by - 4); g.stroke();
    g.fillStyle = "#000"; g.font = "11px sans-serif";
    g.fillText(len >= 1 ? len + " m" : Math.round(len * 100) + " cm", bx + 2, by - 5);
  }

  function sensorDots(g, x, y, yaw) {
    const c = Math.cos(yaw), s = Math.sin(yaw);
    g.fillStyle = "#000";
    for (const [sx, sy] of D.sensor_xy) {
      g.beginPath(); g.arc(px(x + c * sx - s * sy), py(y + s * sx + c * sy), 2, 0, 2 * Math.PI); g.fill();
    }
  }

  // the machine's LEDs (when it lights any): the row of the last change at or before each tick
  const ledAt = new Int32Array(N).fill(-1);
  if (D.leds) {
    let j = -1;
    for (let k = 0; k < N; k++) {
      while (j + 1 < D.leds.length && D.leds[j + 1][0] <= k) j++;
      ledAt[k] = j;
    }
    $("leds-field").hidden = false;
  }
  const soundAt = new Map((D.sounds || []).map(([k, text]) => [k, text]));
  if (D.sounds) $("sound-field").hidden = false;
  const rgb = (r, g_, b, a) => `rgba(${Math.round(r * 255 / 32)},${Math.round(g_ * 255 / 32)},${Math.round(b * 255 / 32)},${a})`;

  function drawLeds(g, x, y, yaw, row) {
    // the body glows in the top LED's colour; the bottom LEDs are two squares at the back corners, the
    // circle 8 dots around the buttons, clockwise from the front (as on the robot)
    const c = Math.cos(yaw), s = Math.sin(yaw);
    const at = (bx, by) => [px(x + c * bx - s * by), py(y + s * bx + c * by)];
    if (row[0] || row[1] || row[2]) {
      g.fillStyle = rgb(row[0], row[1], row[2], 0.55); robotPath(g, x, y, yaw); g.fill();
    }
    [[3, 0.012], [6, -0.012]].forEach(([i, by]) => {
      if (!(row[i] || row[i + 1] || row[i + 2])) return;
      const [qx, qy] = at(-0.01, by);
      g.fillStyle = rgb(row[i], row[i + 1], row[i + 2], 1); g.fillRect(qx - 3, qy - 3, 6, 6);
    });
    for (let k = 0; k < 8; k++) {
      const a = -k * Math.PI / 4, v = row[9 + k];
      const [qx, qy] = at(0.025 + 0.018 * Math.cos(a), 0.018 * Math.sin(a));
      g.beginPath(); g.arc(qx, qy, 2.2, 0, 2 * Math.PI);
      g.fillStyle = v ? `rgba(255,140,0,${0.25 + 0.75 * v / 32})` : "rgba(0,0,0,0.12)"; g.fill();
    }
  }

  function robotPath(g, x, y, yaw) {
    const c = Math.cos(yaw), s = Math.sin(yaw);
    g.beginPath();
    D.outline.forEach(([bx, by], k) => {
      const wx = x + c * bx - s * by, wy = y + s * bx + c * by;
      if (k === 0) g.moveTo(px(wx), py(wy)); else g.lineTo(px(wx), py(wy));
    });
    g.closePath();
  }

  // the chart: each sensor's reading, the colour table's values, the state timeline below
  const CH = { top: 8, bottom: 140, band: 150, left: 62, right: chart.width - 8 };
  const tMax = Math.max(D.t[N - 1], 1e-9);
  let tLo = 0, tHi = tMax;  // the chart's window in time: zoomed by the wheel, panned by dragging
  const cx = (t) => CH.left + (CH.right - CH.left) * (t - tLo) / (tHi - tLo);
  const tAt = (ox) => tLo + (ox - CH.left) / (CH.right - CH.left) * (tHi - tLo);
  const lows = D.readings.map((c) => c.reduce((a, b) => Math.min(a, b), 1023)).concat(Object.values(D.colours));
  const vLo = Math.max(0, lows.reduce((a, b) => Math.min(a, b), 1023) - 40), vHi = 1023 + 10;
  const cy = (v) => CH.bottom - (CH.bottom - CH.top) * (v - vLo) / (vHi - vLo);
  function drawChart(g) {
    g.fillStyle = "#fff"; g.fillRect(0, 0, chart.width, chart.height);
    g.save();
    g.beginPath(); g.rect(CH.left, 0, CH.right - CH.left, chart.height); g.clip();
    for (const [name, value] of Object.entries(D.colours)) {
      g.strokeStyle = "#999"; g.setLineDash([4, 3]); g.lineWidth = 1;
      g.beginPath(); g.moveTo(CH.left, cy(value)); g.lineTo(CH.right, cy(value)); g.stroke();
      g.setLineDash([]);
    }
    const lineColours = ["#1b4f9c", "#d2691e", "#2a9d2a", "#8b008b"];
    let i0 = 0; while (i0 < N - 1 && D.t[i0 + 1] < tLo) i0++;
    let i1 = N - 1; while (i1 > 0 && D.t[i1 - 1] > tHi) i1--;
    D.readings.forEach((col, k) => {
      g.strokeStyle = lineColours[k % lineColours.length]; g.lineWidth = 1.2; g.beginPath();
      for (let i = i0; i <= i1; i++) { if (i === i0) g.moveTo(cx(D.t[i]), cy(col[i])); else g.lineTo(cx(D.t[i]), cy(col[i])); }
      g.stroke();
    });
    for (let i = i0; i <= i1; i++) {  // the state timeline: one band, coloured like the trail
      g.fillStyle = D.states[D.state[i]].colour;
      const a = cx(D.t[i]), b = i + 1 < N ? cx(D.t[i + 1]) : CH.right;
      g.fillRect(a, CH.band, Math.max(1, b - a), 14);
    }
    g.restore();
    // the axes: readings (raw, 0..1023) and time in seconds, with round ticks
    g.font = "10px sans-serif"; g.fillStyle = "#555";
    for (const [name, value] of Object.entries(D.colours)) g.fillText(name + " " + value, 2, cy(value) + 3);
    D.readings.forEach((col, k) => {
      g.fillStyle = lineColours[k % lineColours.length]; g.fillText(D.sensors[k], CH.right - 70 + 35 * k, CH.top + 8);
    });
    g.fillStyle = "#555"; g.fillText("state", 2, CH.band + 11);
    const span = tHi - tLo, pow = Math.pow(10, Math.floor(Math.log10(span / 5)));
    const step = [1, 2, 5, 10].map((k) => k * pow).find((d) => span / d <= 8);
    g.strokeStyle = "#999"; g.lineWidth = 1;
    for (let t = Math.ceil(tLo / step) * step; t <= tHi + 1e-9; t += step) {
      const x = cx(t);
      g.beginPath(); g.moveTo(x, CH.band + 15); g.lineTo(x, CH.band + 19); g.stroke();
      g.fillText(+t.toFixed(6) + "", x - 8, CH.band + 30);
    }
    g.fillText("t (s)", CH.right - 24, CH.band + 40);
    g.fillText("reading (raw, 0..1023)", CH.left + 4, CH.bottom - 2);
  }

  let tick = 0, playing = false, last = null, simTime = 0;
  const img = new Image();
  img.onload = function () { redrawBackground(); frame(); };
  img.src = D.floor;
  function redrawBackground() {
    const g = bgFloor.getContext("2d");
    g.imageSmoothingEnabled = false;
    g.fillStyle = "#f4f4f0"; g.fillRect(0, 0, bgFloor.width, bgFloor.height);  // the floor goes on
    g.drawImage(img, px(ex0), py(ey1), (ex1 - ex0) * scale, (ey1 - ey0) * scale);
    drawObstacles(g);
    drawTrail(g);
    g.strokeStyle = "#c00"; g.lineWidth = 2;  // where each collision began
    for (const k of D.contacts || []) { g.beginPath(); g.arc(px(D.x[k]), py(D.y[k]), 8, 0, 2 * Math.PI); g.stroke(); }
    if (D.other) drawOther(g);
    for (const r of D.robots || []) drawRobotTrail(g, r);
    scaleBar(g);
  }

  // the track's obstacles: boxes and cylinders, dark grey as in the plots
  function drawObstacles(g) {
    if (!D.obstacles) return;
    g.fillStyle = "#6e6e6e"; g.strokeStyle = "#222"; g.lineWidth = 1;
    for (const poly of D.obstacles.polygons) {
      g.beginPath();
      poly.forEach(([x, y], k) => { if (k === 0) g.moveTo(px(x), py(y)); else g.lineTo(px(x), py(y)); });
      g.closePath(); g.fill(); g.stroke();
    }
    for (const [x, y, r] of D.obstacles.cylinders) {
      g.beginPath(); g.arc(px(x), py(y), r * scale, 0, 2 * Math.PI); g.fill(); g.stroke();
    }
  }

  // a scene's other robots: each one's path in its colour
  function drawRobotTrail(g, r) {
    g.strokeStyle = r.colour; g.lineWidth = 1.4; g.setLineDash([5, 3]);
    g.beginPath();
    r.x.forEach((x, i) => { if (i === 0) g.moveTo(px(x), py(r.y[i])); else g.lineTo(px(x), py(r.y[i])); });
    g.stroke(); g.setLineDash([]);
  }

  // the proximity sensors the machine reads: a ray from each, to the distance its reading means by
  // Enki's response (F(x) = m (c - x0^2) / (x^2 - 2 x0 x + c), in cm), faint at full range when it reads ~0
  function proxDistance(v) {
    const [m, x0, c] = D.prox.response;
    if (v >= m) return x0 / 100;
    return (x0 + Math.sqrt(Math.max(0, x0 * x0 - c + m * (c - x0 * x0) / v))) / 100;
  }
  function drawRays(g, x, y, yaw) {
    if (!D.prox) return;
    const c = Math.cos(yaw), s = Math.sin(yaw);
    D.prox.sensors.forEach(([sx, sy, h], k) => {
      const v = D.prox.values[k][tick];
      const wx = x + c * sx - s * sy, wy = y + s * sx + c * sy;
      const seen = v > 40, d = seen ? Math.min(D.prox.range, proxDistance(v)) : D.prox.range;
      g.strokeStyle = seen ? "rgba(220,20,60,0.95)" : "rgba(220,20,60,0.25)"; g.lineWidth = seen ? 2 : 1;
      g.beginPath(); g.moveTo(px(wx), py(wy));
      g.lineTo(px(wx + d * Math.cos(yaw + h)), py(wy + d * Math.sin(yaw + h))); g.stroke();
    });
    $("prox").textContent = D.prox.names.map((n, k) => n + " " + D.prox.values[k][tick]).join(" \u00b7 ");
  }
  if (D.prox) $("prox-field").hidden = false;
  if (D.collisions !== null && D.collisions !== undefined) {
    $("collisions-field").hidden = false;
    $("collisions").textContent = String(D.collisions);
  }

  function ledRowAt(changes, k) {  // the LED row of the last change at or before tick k
    let row = null;
    for (const [at, r] of changes) { if (at > k) break; row = r; }
    return row;
  }

  // thymio-fsm compare: B's path beside A's, dashed in orange, and where the two first part
  const OTHER = "#d2691e";
  function drawOther(g) {
    const o = D.other;
    g.setLineDash([6, 4]); g.lineWidth = 3.2; g.strokeStyle = "rgba(0,0,0,0.45)";
    for (const pass of [0, 1]) {
      g.beginPath();
      o.x.forEach((x, i) => { if (i === 0) g.moveTo(px(x), py(o.y[i])); else g.lineTo(px(x), py(o.y[i])); });
      g.stroke();
      g.lineWidth = 1.6; g.strokeStyle = OTHER;
    }
    g.setLineDash([]);
    for (const k of [o.decision, o.path]) {
      if (k === null || k >= N) continue;
      g.strokeStyle = "#c00"; g.lineWidth = 2;
      g.beginPath(); g.arc(px(D.x[k]), py(D.y[k]), 7, 0, 2 * Math.PI); g.stroke();
    }
  }
  drawChart(bgChart.getContext("2d"));
  $("colours-from").textContent = D.colours_from;

  function frame() {
    const g = floor.getContext("2d");
    g.clearRect(0, 0, floor.width, floor.height);
    g.drawImage(bgFloor, 0, 0);
    g.setLineDash([4, 3]); g.strokeStyle = "#555"; g.lineWidth = 1.2;   // the odometry's ghost
    robotPath(g, D.ox[tick], D.oy[tick], D.oyaw[tick]); g.stroke(); g.setLineDash([]);
    g.fillStyle = "rgba(255,255,255,0.9)"; g.strokeStyle = "#000"; g.lineWidth = 1.5;
    robotPath(g, D.x[tick], D.y[tick], D.yaw[tick]); g.fill(); g.stroke();
    if (ledAt[tick] >= 0) {
      const row = D.leds[ledAt[tick]][1];
      drawLeds(g, D.x[tick], D.y[tick], D.yaw[tick], row);
      $("leds").textContent = `top ${row.slice(0, 3).join(",")} \u00b7 bottom ${row.slice(3, 6).join(",")} / ` +
        `${row.slice(6, 9).join(",")} \u00b7 circle ${row.slice(9).join(",")}`;
    }
    if (D.sounds) $("sound").textContent = soundAt.get(tick) || "-";
    sensorDots(g, D.x[tick], D.y[tick], D.yaw[tick]);
    drawRays(g, D.x[tick], D.y[tick], D.yaw[tick]);
    for (const r of D.robots || []) {  // a scene's other robots, at the same tick (their last pose once done)
      const k = Math.min(tick, r.x.length - 1);
      g.fillStyle = "rgba(255,255,255,0.9)"; g.strokeStyle = r.colour; g.lineWidth = 2;
      robotPath(g, r.x[k], r.y[k], r.yaw[k]); g.fill(); g.stroke();
      const row = r.leds ? ledRowAt(r.leds, k) : null;
      if (row) drawLeds(g, r.x[k], r.y[k], r.yaw[k], row);
    }
    if (D.other) {  // B at the same tick (its last pose once its run has ended)
      const k = Math.min(tick, D.other.x.length - 1);
      g.strokeStyle = OTHER; g.lineWidth = 1.8;
      robotPath(g, D.other.x[k], D.other.y[k], D.other.yaw[k]); g.stroke();
    }
    const c = chart.getContext("2d");
    c.drawImage(bgChart, 0, 0);
    c.strokeStyle = "#000"; c.lineWidth = 1;
    c.beginPath(); c.moveTo(cx(D.t[tick]), CH.top); c.lineTo(cx(D.t[tick]), CH.band + 14); c.stroke();
    $("tick").textContent = tick;
    $("time").textContent = D.t[tick].toFixed(2);
    $("state").textContent = D.states[D.state[tick]].name;
    $("x").textContent = D.x[tick].toFixed(3);
    $("y").textContent = D.y[tick].toFixed(3);
    const deg = D.yaw[tick] * 180 / Math.PI;  // the yaw is unwrapped (it counts whole turns); show it in [-180, 180)
    $("yaw").textContent = ((((deg + 180) % 360) + 360) % 360 - 180).toFixed(1);
    $("v").textContent = D.v[tick].toFixed(3);
    $("w").textContent = D.w[tick].toFixed(3);
    $("scrub").value = tick;
  }

  function seek(k) {
    tick = Math.max(0, Math.min(N - 1, Math.floor(k)));
    simTime = D.t[tick];
    frame();
  }
  function loop(now) {
    if (!playing) return;
    if (last !== null) {
      simTime += (now - last) / 1000 * Number($("speed").value);
      while (tick < N - 1 && D.t[tick + 1] <= simTime) tick++;
      if (tick >= N - 1) { playing = false; $("play").textContent = "play"; }
    }
    last = now;
    frame();
    if (playing) requestAnimationFrame(loop);
  }
  $("play").addEventListener("click", function () {
    playing = !playing;
    this.textContent = playing ? "pause" : "play";
    if (playing) { if (tick >= N - 1) seek(0); last = null; requestAnimationFrame(loop); }
  });
  $("scrub").max = N - 1;
  $("scrub").addEventListener("input", (e) => seek(Number(e.target.value)));
  function zoomTo(lo, hi) {  // keep the window inside the run and at least a second wide
    const w = Math.min(tMax, Math.max(1, hi - lo));
    lo = Math.max(0, Math.min(tMax - w, lo));
    tLo = lo; tHi = lo + w;
    $("window").textContent = tLo.toFixed(1) + " to " + tHi.toFixed(1);
    drawChart(bgChart.getContext("2d")); frame();
  }
  let drag = null;
  chart.addEventListener("wheel", (e) => {
    e.preventDefault();
    const at = tAt(e.offsetX), k = e.deltaY < 0 ? 0.8 : 1.25;
    zoomTo(at - (at - tLo) * k, at + (tHi - at) * k);
  }, { passive: false });
  chart.addEventListener("mousedown", (e) => { drag = { x: e.offsetX, lo: tLo, moved: false }; });
  chart.addEventListener("mousemove", (e) => {
    if (!drag || Math.abs(e.offsetX - drag.x) < 3) return;
    drag.moved = true;
    const dt = (e.offsetX - drag.x) / (CH.right - CH.left) * (tHi - tLo);
    zoomTo(drag.lo - dt, drag.lo - dt + (tHi - tLo));
  });
  chart.addEventListener("mouseup", () => { setTimeout(() => { drag = null; }, 0); });
  chart.addEventListener("dblclick", () => zoomTo(0, tMax));
  chart.addEventListener("click", (e) => {
    if (drag && drag.moved) return;  // the end of a pan, not a seek
    const t = tAt(e.offsetX);
    let k = 0; while (k < N - 1 && D.t[k + 1] <= t) k++;
    seek(k);
  });

  function seekLink(text, k) {
    const a = document.createElement("span");
    a.className = "seek"; a.textContent = text; a.dataset.tick = k;
    a.addEventListener("click", (e) => { e.stopPropagation(); seek(k); });
    return a;
  }
  const legend = $("legend");
  D.states.forEach((s) => {
    const row = document.createElement("div");
    const sw = document.createElement("i"); sw.style.background = s.colour;
    row.appendChild(sw); row.appendChild(document.createTextNode(s.name)); legend.appendChild(row);
  });
  if (!D.laps.length) { $("laps").style.display = "none"; $("laps-head").style.display = "none"; }
  const body = $("laps").querySelector("tbody");
  for (const lap of D.laps) {
    const tr = document.createElement("tr");
    tr.className = lap.good ? "good" : "bad";
    const cells = [seekLink(String(lap.index + 1), lap.start), lap.good ? "yes" : "no", lap.time.toFixed(1)];
    for (const c of cells) { const td = document.createElement("td"); td.append(c); tr.appendChild(td); }
    const td = document.createElement("td");
    lap.bad.forEach((b, i) => {
      if (i) td.append(", ");
      td.append(seekLink(b.stretch + " " + b.offset_cm + " cm (band " + b.tolerance_cm + ")", b.tick));
    });
    tr.appendChild(td);
    tr.addEventListener("click", () => seek(lap.start));
    body.appendChild(tr);
  }
  if (D.differences.length) {  // replay --html: the recorded and the replayed decision, side by side
    const box = $("diffs");
    box.innerHTML = "<b>Where the edited machine decides differently</b> (" + D.differences.length + " ticks)";
    const table = document.createElement("table");
    table.innerHTML = "<thead><tr><th>tick</th><th>recorded</th><th>replayed</th></tr></thead>";
    const tb = document.createElement("tbody");
    for (const d of D.differences.slice(0, 500)) {
      const tr = document.createElement("tr");
      const t0 = document.createElement("td"); t0.append(seekLink(String(d.tick), d.tick));
      const t1 = document.createElement("td"); t1.className = "diff-rec"; t1.textContent = d.recorded;
      const t2 = document.createElement("td"); t2.className = "diff-new"; t2.textContent = d.replayed;
      tr.append(t0, t1, t2); tb.appendChild(tr);
    }
    table.appendChild(tb); box.appendChild(table);
  }
  if (D.other) {
    const o = D.other, box = $("other");
    box.innerHTML = "<b>Compared with</b> (orange, dashed): ";
    box.append(o.label);
    const when = (k, what) => {
      const p = document.createElement("div");
      if (k === null) { p.textContent = what + ": never"; } else { p.append(what + ": "); p.append(seekLink("tick " + k + " (t " + D.t[Math.min(k, N - 1)].toFixed(2) + " s)", k)); }
      box.appendChild(p);
    };
    when(o.decision, "first different decision");
    when(o.path, "paths part (over 1 cm)");
  }
  const m = /tick=(\d+)/.exec(window.location.hash);
  seek(m ? Number(m[1]) : 0);
  const z = /zoom=([\d.]+),([\d.]+)/.exec(window.location.hash);
  zoomTo(z ? Number(z[1]) : 0, z ? Number(z[2]) : tMax);
  window.viewer = { seek: seek, tick: () => tick, length: N, zoom: zoomTo, window: () => [tLo, tHi] };
})();
