/* track-twin live dashboard: draws what the server sends over /ws (no computation of its own
 * beyond layout). State for tests and curious users: window.dashboardState. */
(function () {
  "use strict";

  const PLOT_SPAN_S = 10; // seconds of sim time visible in the time-history plot
  const S = (window.dashboardState = {
    connected: false, frames: 0, status: "connecting", statusMessage: "", simT: null, step: null,
    topics: {}, selection: null, hello: null, alarms: [], peaks: {}, vmNow: {}, epoch: null,
    track: { draws: 0, lastT: null, links: 0 },
    plot: { points: 0, lastT: null, lastVm: null, entry: null, updates: 0 },
    errors: [],
  });

  const $ = (id) => document.getElementById(id);
  const el = {
    body: document.body, banner: $("banner"), clock: $("clock"), warmup: $("warmup"),
    track: $("track"), overlay: $("track-overlay"), colourbar: $("colourbar"), plot: $("plot"),
    select: $("link-select"), entryLabel: $("entry-label"), peaks: $("peaks"), alarms: $("alarms"),
    alarmCount: $("alarm-count"), topics: document.querySelector("#topics tbody"), foxglove: $("foxglove"),
    resetPeaks: $("reset-peaks"),
  };

  let ws = null;
  let last = null; // last frame
  let hist = { t: [], vm: [], s1: [], s2: [], s3: [] };
  let view = null; // track view box relative to the chassis
  let plot = null;
  let segmentsForPick = [];

  // ---------------------------------------------------------------- connection
  function connect() {
    const url = (location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws";
    ws = new WebSocket(url);
    ws.onopen = () => { S.connected = true; };
    ws.onmessage = (ev) => {
      let msg;
      try { msg = JSON.parse(ev.data); } catch (e) { S.errors.push(String(e)); return; }
      if (msg.type === "hello") onHello(msg);
      else if (msg.type === "frame") onFrame(msg);
    };
    ws.onclose = () => {
      S.connected = false;
      setBanner("disconnected", "Dashboard server unreachable: reconnecting…");
      showOverlay("Dashboard server unreachable");
      setTimeout(connect, 1000);
    };
    ws.onerror = () => { /* onclose follows */ };
  }

  function send(obj) { if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(obj)); }

  function onHello(h) {
    S.hello = h;
    el.foxglove.textContent = h.foxglove
      ? "Foxglove / PlotJuggler: open a Foxglove WebSocket connection to " + h.foxglove
      : "Foxglove server off";
  }

  // ---------------------------------------------------------------- frames
  function onFrame(f) {
    last = f;
    S.frames += 1;
    S.topics = f.topics;
    S.epoch = f.epoch;
    updateStatus(f);
    updateTopics(f);
    if (f.stress) {
      S.simT = f.stress.t;
      S.step = f.stress.step;
      el.warmup.classList.toggle("hidden", !f.stress.warmup);
      f.stress.links.forEach((lk, i) => { S.peaks[lk] = f.stress.peak_mpa[i]; S.vmNow[lk] = f.stress.vm_mpa[i]; });
      updateSelect(f.stress.entries);
    }
    el.clock.textContent = "t = " + (S.simT == null ? "–" : S.simT.toFixed(3)) + " s · step " +
      (S.step == null ? "–" : S.step);
    if (f.track && f.stress) drawTrack(f);
    drawColourbar(f);
    if (f.history) updateHistory(f.history);
    drawPeaks(f);
    updateAlarms(f.alarms);
  }

  function setBanner(kind, message) {
    S.status = kind;
    S.statusMessage = message;
    el.body.dataset.status = kind;
    el.banner.className = "banner " + kind;
    el.banner.textContent = message;
  }

  function showOverlay(text) {
    if (text) { el.overlay.textContent = text; el.overlay.classList.remove("hidden"); }
    else el.overlay.classList.add("hidden");
  }

  function updateStatus(f) {
    const st = f.status;
    if (st.kind === "live") {
      const r = f.topics["/track/link_stress"];
      setBanner("live", "live · " + (r ? r.rate.toFixed(0) : "?") + " Hz stress input");
      showOverlay(null);
      return;
    }
    setBanner(st.kind, st.message);
    if (st.kind === "not_running") showOverlay("Suite not running\nwaiting for data…");
    else if (st.kind === "stopped") showOverlay("Suite stopped: showing the last state");
    else if ((st.topics || []).includes("/track/body_states")) showOverlay("Track frozen: /track/body_states silent");
    else showOverlay(null);
  }

  function updateTopics(f) {
    const rows = [];
    for (const [name, d] of Object.entries(f.topics)) {
      const lag = f.stats[name] && f.stats[name].p99_ms != null ? f.stats[name].p99_ms.toFixed(1) + " ms" : "–";
      rows.push("<tr><td>" + esc(name) + "</td><td class=\"" + d.state + "\">" + d.state + "</td><td>" +
        d.rate.toFixed(0) + " Hz</td><td>" + (d.age == null ? "never" : d.age.toFixed(1) + " s ago") +
        "</td><td>" + d.publishers + "</td><td>" + d.lost + "</td><td>" + lag + "</td></tr>");
    }
    el.topics.innerHTML = rows.join("");
  }

  function esc(s) {
    return String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", "\"": "&quot;", "'": "&#39;" }[c]));
  }

  // ---------------------------------------------------------------- link selector
  let selectKey = "";
  function updateSelect(entries) {
    const key = entries.map((e) => e.join(":")).join(",");
    if (key === selectKey) return;
    selectKey = key;
    const multi = new Set(entries.map((e) => e[0])).size !== entries.length;
    el.select.innerHTML = entries.map((e) =>
      "<option value=\"" + e[0] + ":" + e[1] + "\">" + e[0] + (multi ? " · el. " + e[1] : "") + "</option>").join("");
    if (S.selection) el.select.value = S.selection.join(":");
  }

  function select(link, element) {
    S.selection = [link, element];
    el.select.value = link + ":" + element;
    hist = { t: [], vm: [], s1: [], s2: [], s3: [] };
    send({ select: [link, element] });
  }

  el.select.addEventListener("change", () => {
    const [lk, elm] = el.select.value.split(":").map(Number);
    select(lk, elm);
  });
  el.resetPeaks.addEventListener("click", () => send({ reset_peaks: true }));

  // ---------------------------------------------------------------- time history (uPlot)
  function makePlot() {
    const w = el.plot.clientWidth || 600;
    const axis = { stroke: "#9aa0a8", grid: { stroke: "#2e333b", width: 1 }, ticks: { stroke: "#2e333b" } };
    plot = new uPlot({
      width: w, height: 260,
      scales: { x: { time: false } },
      axes: [Object.assign({ label: "sim time (s)" }, axis), Object.assign({ label: "stress (MPa)", size: 60 }, axis)],
      series: [
        { label: "t (s)", value: (u, v) => (v == null ? "–" : v.toFixed(3)) },
        { label: "von Mises", stroke: "#f66b19", width: 2, value: (u, v) => (v == null ? "–" : v.toFixed(1)) },
        { label: "σ1", stroke: "#36aaf9", width: 1.25, value: (u, v) => (v == null ? "–" : v.toFixed(1)) },
        { label: "σ2", stroke: "#72fe5e", width: 1.25, value: (u, v) => (v == null ? "–" : v.toFixed(1)) },
        { label: "σ3", stroke: "#c39bff", width: 1.25, value: (u, v) => (v == null ? "–" : v.toFixed(1)) },
      ],
    }, [[], [], [], [], []], el.plot);
  }

  function updateHistory(h) {
    const sel = h.entry;
    if (!S.selection || S.selection[0] !== sel[0] || S.selection[1] !== sel[1]) {
      if (!S.selection) S.selection = sel.slice();
      else if (!h.full) return; // frames for the old selection still in flight
      S.selection = sel.slice();
      el.select.value = sel.join(":");
    }
    if (h.full) hist = { t: [], vm: [], s1: [], s2: [], s3: [] };
    for (let i = 0; i < h.t.length; i++) {
      hist.t.push(h.t[i]); hist.vm.push(h.vm_mpa[i]); hist.s1.push(h.s1_mpa[i]);
      hist.s2.push(h.s2_mpa[i]); hist.s3.push(h.s3_mpa[i]);
    }
    const keepFrom = hist.t.length ? hist.t[hist.t.length - 1] - (S.hello ? S.hello.history_window : 30) : 0;
    let cut = 0;
    while (cut < hist.t.length && hist.t[cut] < keepFrom) cut++;
    if (cut) for (const k of Object.keys(hist)) hist[k].splice(0, cut);
    el.entryLabel.textContent = "link " + sel[0] + " · element " + sel[1] + " · bins of " +
      (h.bin * 1000).toFixed(0) + " ms";
    if (!h.t.length && !h.full) return;
    const n = hist.t.length;
    let from = 0;
    if (n) { const t0 = hist.t[n - 1] - PLOT_SPAN_S; while (from < n && hist.t[from] < t0) from++; }
    if (!plot) makePlot();
    plot.setData([hist.t.slice(from), hist.vm.slice(from), hist.s1.slice(from), hist.s2.slice(from), hist.s3.slice(from)]);
    S.plot.points = n - from;
    S.plot.updates += 1;
    S.plot.entry = sel.slice();
    S.plot.lastT = n ? hist.t[n - 1] : null;
    S.plot.lastVm = n ? hist.vm[n - 1] : null;
    el.plot.dataset.points = String(S.plot.points);
    el.plot.dataset.lastT = S.plot.lastT == null ? "" : String(S.plot.lastT);
    el.plot.dataset.lastVm = S.plot.lastVm == null ? "" : String(S.plot.lastVm);
  }

  window.addEventListener("resize", () => { if (plot) plot.setSize({ width: el.plot.clientWidth, height: 260 }); });

  // ---------------------------------------------------------------- track canvas
  function fitCanvas(c) {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(c.clientWidth * dpr)), h = Math.max(1, Math.round(c.clientHeight * dpr));
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
    return dpr;
  }

  function drawTrack(f) {
    const c = el.track, ctx = c.getContext("2d");
    const dpr = fitCanvas(c);
    const tr = f.track, seg = tr.segments;
    const cx = tr.chassis ? tr.chassis[0] : 0;
    // view box relative to the chassis: grows to hold everything seen this epoch
    let x0 = Infinity, x1 = -Infinity, y0 = 0, y1 = -Infinity;
    for (let i = 0; i < seg.length; i += 2) {
      if (seg[i] == null) continue;
      x0 = Math.min(x0, seg[i] - cx); x1 = Math.max(x1, seg[i] - cx);
      y0 = Math.min(y0, seg[i + 1]); y1 = Math.max(y1, seg[i + 1]);
    }
    for (const w of tr.wheels) { x0 = Math.min(x0, w[1] - cx - w[3]); x1 = Math.max(x1, w[1] - cx + w[3]); y1 = Math.max(y1, w[2] + w[3]); }
    if (tr.chassis) y1 = Math.max(y1, tr.chassis[1] + 0.2);
    if (!view || view.epoch !== f.epoch) view = { x0, x1, y0, y1, epoch: f.epoch };
    else view = { x0: Math.min(view.x0, x0), x1: Math.max(view.x1, x1), y0: Math.min(view.y0, y0), y1: Math.max(view.y1, y1), epoch: f.epoch };
    const pad = 0.15, W = c.width, H = c.height;
    const sc = Math.min(W / (view.x1 - view.x0 + 2 * pad), H / (view.y1 - view.y0 + 2 * pad));
    const ox = W / 2 - sc * ((view.x0 + view.x1) / 2), oy = H / 2 + sc * ((view.y0 + view.y1) / 2);
    const X = (x) => ox + sc * (x - cx), Y = (y) => oy - sc * y;

    ctx.clearRect(0, 0, W, H);
    // ground
    ctx.strokeStyle = "#5b616b"; ctx.lineWidth = 2 * dpr;
    ctx.beginPath(); ctx.moveTo(0, Y(0)); ctx.lineTo(W, Y(0)); ctx.stroke();
    ctx.fillStyle = "#1b1e23"; ctx.fillRect(0, Y(0), W, H - Y(0));
    // chassis
    if (tr.chassis) {
      const [chx, chy, cth] = tr.chassis;
      ctx.save(); ctx.translate(X(chx), Y(chy)); ctx.rotate(-cth);
      ctx.fillStyle = "rgba(229, 191, 26, 0.18)"; ctx.strokeStyle = "rgba(229, 191, 26, 0.5)"; ctx.lineWidth = dpr;
      ctx.fillRect(-1.3 * sc, -0.125 * sc, 2.6 * sc, 0.25 * sc); ctx.strokeRect(-1.3 * sc, -0.125 * sc, 2.6 * sc, 0.25 * sc);
      ctx.restore();
    }
    // wheels
    for (const [b, wx, wy, r, th] of tr.wheels) {
      ctx.strokeStyle = b === 3 ? "#d08a2a" : "#7d8590"; ctx.lineWidth = 2 * dpr;
      ctx.beginPath(); ctx.arc(X(wx), Y(wy), r * sc, 0, 2 * Math.PI); ctx.stroke();
      ctx.beginPath(); ctx.moveTo(X(wx), Y(wy)); ctx.lineTo(X(wx + r * Math.cos(th)), Y(wy + r * Math.sin(th))); ctx.stroke();
    }
    // links
    const colour = {};
    f.stress.links.forEach((lk, i) => { colour[lk] = f.stress.colours[i]; });
    const sel = S.selection ? S.selection[0] : null;
    segmentsForPick = [];
    ctx.lineCap = "round";
    let drawn = 0;
    tr.links.forEach((lk, i) => {
      const a = seg.slice(4 * i, 4 * i + 4);
      if (a.some((v) => v == null)) return;
      segmentsForPick.push([lk, (a[0] + a[2]) / 2 - cx, (a[1] + a[3]) / 2]);
      if (lk === sel) {
        ctx.strokeStyle = "#ffffff"; ctx.lineWidth = 0.075 * sc;
        ctx.beginPath(); ctx.moveTo(X(a[0]), Y(a[1])); ctx.lineTo(X(a[2]), Y(a[3])); ctx.stroke();
      }
      ctx.strokeStyle = colour[lk] || "#8a8a8a"; ctx.lineWidth = 0.05 * sc;
      ctx.beginPath(); ctx.moveTo(X(a[0]), Y(a[1])); ctx.lineTo(X(a[2]), Y(a[3])); ctx.stroke();
      drawn++;
    });
    // pins and labels
    ctx.fillStyle = "#101216";
    tr.links.forEach((lk, i) => {
      const a = seg.slice(4 * i, 4 * i + 4);
      if (a[0] == null) return;
      ctx.beginPath(); ctx.arc(X(a[0]), Y(a[1]), 0.012 * sc, 0, 2 * Math.PI); ctx.fill();
    });
    ctx.fillStyle = "#e6e6e6"; ctx.font = (12 * dpr) + "px system-ui, sans-serif"; ctx.textAlign = "center";
    for (const [lk, mx, my] of segmentsForPick) {
      if (lk === 13 || lk === sel) ctx.fillText(String(lk), ox + sc * mx, Y(my) + (my < 0.5 ? 22 : -14) * dpr);
    }
    S.track.draws += 1;
    S.track.lastT = tr.t;
    S.track.links = drawn;
    c.dataset.draws = String(S.track.draws);
    c.dataset.simT = String(tr.t);
    c.dataset.links = String(drawn);
    view.map = { ox, sc, oy, dpr };
  }

  el.track.addEventListener("click", (ev) => {
    if (!view || !view.map || !segmentsForPick.length) return;
    const r = el.track.getBoundingClientRect(), m = view.map;
    const px = (ev.clientX - r.left) * m.dpr, py = (ev.clientY - r.top) * m.dpr;
    const wx = (px - m.ox) / m.sc, wy = (m.oy - py) / m.sc;
    let best = null, bd = 0.2;
    for (const [lk, mx, my] of segmentsForPick) {
      const d = Math.hypot(mx - wx, my - wy);
      if (d < bd) { bd = d; best = lk; }
    }
    if (best != null && last && last.stress) {
      const e = last.stress.entries.find((x) => x[0] === best);
      if (e) select(e[0], e[1]);
    }
  });

  // ---------------------------------------------------------------- colour bar
  function drawColourbar(f) {
    const c = el.colourbar, ctx = c.getContext("2d");
    const dpr = fitCanvas(c);
    const W = c.width, H = c.height;
    ctx.clearRect(0, 0, W, H);
    if (!f.stress) return;
    const sc = f.stress.scale, m = 40 * dpr, bw = W - 2 * m, top = 4 * dpr, bh = 14 * dpr;
    const g = ctx.createLinearGradient(m, 0, m + bw, 0);
    for (const [x, col] of sc.stops) g.addColorStop(x, col);
    ctx.fillStyle = g; ctx.fillRect(m, top, bw, bh);
    ctx.fillStyle = "#9aa0a8"; ctx.strokeStyle = "#9aa0a8"; ctx.font = (11 * dpr) + "px system-ui, sans-serif";
    ctx.textAlign = "center";
    const n = 5;
    for (let i = 0; i <= n; i++) {
      const v = sc.min_mpa + (sc.max_mpa - sc.min_mpa) * i / n, x = m + bw * i / n;
      ctx.beginPath(); ctx.moveTo(x, top + bh); ctx.lineTo(x, top + bh + 4 * dpr); ctx.stroke();
      ctx.fillText(v.toFixed(v < 10 ? 1 : 0), x, top + bh + 16 * dpr);
    }
    ctx.textAlign = "left";
    ctx.fillText("von Mises (MPa) · scale: max of the last " + (sc.window_s || 10).toFixed(0) + " s", m, H - 2 * dpr);
    ctx.textAlign = "right";
    ctx.fillText("alarm " + sc.alarm_mpa.toFixed(0) + " MPa (" + Math.round(100 * sc.alarm_mpa / sc.yield_mpa) +
      " % of yield " + sc.yield_mpa.toFixed(0) + " MPa)" + (sc.alarm_mpa > sc.max_mpa ? ", above this scale" : ""), W - m, H - 2 * dpr);
    for (const [v, col] of [[sc.alarm_mpa, "#d29922"], [sc.yield_mpa, "#f85149"]]) {
      if (v > sc.max_mpa) continue;
      const x = m + bw * (v - sc.min_mpa) / (sc.max_mpa - sc.min_mpa);
      ctx.strokeStyle = col; ctx.lineWidth = 2 * dpr; ctx.beginPath(); ctx.moveTo(x, top - 2); ctx.lineTo(x, top + bh + 2); ctx.stroke();
    }
    el.colourbar.dataset.maxMpa = String(sc.max_mpa);
  }

  // ---------------------------------------------------------------- peaks bar chart
  function drawPeaks(f) {
    const c = el.peaks, ctx = c.getContext("2d");
    const dpr = fitCanvas(c);
    const W = c.width, H = c.height;
    ctx.clearRect(0, 0, W, H);
    if (!f.stress) return;
    const s = f.stress, n = s.links.length, ml = 44 * dpr, mb = 22 * dpr, mt = 8 * dpr;
    const finite = s.peak_mpa.concat(s.vm_mpa).filter((v) => v != null);
    const ymax = Math.max(s.scale.max_mpa, ...finite, 1);
    const bw = (W - ml - 8 * dpr) / n, Y = (v) => H - mb - (H - mb - mt) * v / ymax;
    ctx.strokeStyle = "#2e333b"; ctx.fillStyle = "#9aa0a8"; ctx.font = (11 * dpr) + "px system-ui, sans-serif";
    ctx.textAlign = "right";
    for (let i = 0; i <= 4; i++) {
      const v = ymax * i / 4;
      ctx.beginPath(); ctx.moveTo(ml, Y(v)); ctx.lineTo(W, Y(v)); ctx.stroke();
      ctx.fillText(v.toFixed(0), ml - 4 * dpr, Y(v) + 4 * dpr);
    }
    const sel = S.selection ? S.selection[0] : null;
    ctx.textAlign = "center";
    for (let i = 0; i < n; i++) {
      const lk = s.links[i], p = s.peak_mpa[i], v = s.vm_mpa[i], x = ml + i * bw;
      if (p != null) {
        ctx.fillStyle = p > s.scale.alarm_mpa ? "#f85149" : (lk === sel ? "#f0f0f0" : "#4662d7");
        ctx.fillRect(x + bw * 0.15, Y(p), bw * 0.7, Y(0) - Y(p));
      }
      if (v != null) { ctx.fillStyle = "#faba39"; ctx.beginPath(); ctx.arc(x + bw / 2, Y(v), 2.5 * dpr, 0, 2 * Math.PI); ctx.fill(); }
      if (lk % 5 === 0 || lk === 13 || lk === sel) { ctx.fillStyle = lk === sel ? "#ffffff" : "#9aa0a8"; ctx.fillText(String(lk), x + bw / 2, H - 6 * dpr); }
    }
    if (s.scale.alarm_mpa <= ymax) {
      ctx.strokeStyle = "#d29922"; ctx.setLineDash([6 * dpr, 4 * dpr]); ctx.beginPath();
      ctx.moveTo(ml, Y(s.scale.alarm_mpa)); ctx.lineTo(W, Y(s.scale.alarm_mpa)); ctx.stroke(); ctx.setLineDash([]);
    }
    ctx.save(); ctx.translate(12 * dpr, H / 2); ctx.rotate(-Math.PI / 2); ctx.fillStyle = "#9aa0a8"; ctx.fillText("MPa", 0, 0); ctx.restore();
  }

  // ---------------------------------------------------------------- alarms
  function updateAlarms(alarms) {
    S.alarms = alarms;
    el.alarmCount.textContent = String(alarms.filter((a) => a.active).length);
    if (!alarms.length) { el.alarms.innerHTML = "<li class=\"none\">none</li>"; return; }
    el.alarms.innerHTML = alarms.map((a) =>
      "<li class=\"" + a.level + (a.active ? "" : " cleared") + "\"><span class=\"lvl\">" + a.level + "</span>" +
      esc(a.name) + ": " + esc(a.message) + " <span class=\"hint\">(" + a.source + ", " + a.age.toFixed(0) + " s" +
      (a.active ? "" : ", cleared") + ")</span></li>").join("");
  }

  connect();
})();
