#include "live_page.hpp"

namespace divcam::daemon {

// Self-contained (no script or style from elsewhere: the node may have no network). It
// polls /status once a second and keeps the distances of the last 60 s for the plot.
std::string_view live_page() {
  return R"html(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>divcam</title>
<style>
body { font-family: sans-serif; margin: 1em; background: #111; color: #eee; }
main { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }
img { max-width: 100%; border: 1px solid #444; }
table { border-collapse: collapse; }
td { padding: 0.2em 0.8em 0.2em 0; }
td:first-child { color: #aaa; }
canvas { border: 1px solid #444; background: #000; }
</style>
</head>
<body>
<h1>divcam</h1>
<main>
<img id="stream" src="/stream" alt="the undistorted stream">
<section>
<table>
<tr><td>source</td><td id="source">-</td></tr>
<tr><td>alpha</td><td id="alpha">-</td></tr>
<tr><td>fps</td><td id="fps">-</td></tr>
<tr><td>frames published</td><td id="published">-</td></tr>
<tr><td>drops</td><td id="drops">-</td></tr>
<tr><td>track distance</td><td id="distance">-</td></tr>
</table>
<p>track distance (m), last minute</p>
<canvas id="plot" width="480" height="200"></canvas>
</section>
</main>
<script>
"use strict";
const history = [];  // [seconds, metres or null]
function text(id, value) { document.getElementById(id).textContent = value; }
function draw() {
  const canvas = document.getElementById("plot"), g = canvas.getContext("2d");
  g.clearRect(0, 0, canvas.width, canvas.height);
  const now = Date.now() / 1000, known = history.filter(p => p[1] !== null).map(p => p[1]);
  if (known.length === 0) return;
  let lo = Math.min(...known), hi = Math.max(...known);
  if (hi - lo < 0.1) { lo -= 0.05; hi += 0.05; }
  g.fillStyle = "#aaa";
  g.fillText(hi.toFixed(3), 2, 10);
  g.fillText(lo.toFixed(3), 2, canvas.height - 2);
  g.strokeStyle = "#4c4";
  g.beginPath();
  let drawing = false;
  for (const [t, d] of history) {
    if (d === null) { drawing = false; continue; }
    const x = canvas.width * (1 - (now - t) / 60), y = canvas.height * (hi - d) / (hi - lo);
    if (drawing) g.lineTo(x, y); else g.moveTo(x, y);
    drawing = true;
  }
  g.stroke();
}
async function poll() {
  try {
    const s = await (await fetch("/status", {cache: "no-store"})).json();
    text("source", s.source + " (" + s.width + "x" + s.height + ")");
    text("alpha", s.alpha === undefined ? (s.calibration || "not calibrated") : s.alpha.toFixed(5));
    text("fps", s.fps.toFixed(1));
    text("published", s.frames_published);
    text("drops", Object.entries(s.drops || {}).map(([k, v]) => k + " " + v).join(", ") || "none");
    const m = s.measurement, d = m && m.ok ? m.track_distance_m : null;
    text("distance", d === null ? "no trusted distance" : d.toFixed(3) + " \u00b1 " + m.sigma_m.toFixed(3) + " m");
    const now = Date.now() / 1000;
    history.push([now, d]);
    while (history.length && history[0][0] < now - 60) history.shift();
    draw();
  } catch (e) {
    text("fps", "no answer from the node");
  }
}
poll();
setInterval(poll, 1000);
</script>
</body>
</html>
)html";
}

}  // namespace divcam::daemon
