/* exotendon interactive report (docs/report.md). Hand-written SVG, no library, no network.
 * Reads the JSON payload of <script id="report-data"> (exotendon.report.report_payload),
 * draws the charts and keeps its state in window.exotendonReport (read by the browser test). */
(function () {
  "use strict";
  var el = document.getElementById("report-data");
  if (!el) { return; }
  var D = JSON.parse(el.textContent);
  var NS = "http://www.w3.org/2000/svg";
  // Okabe & Ito (2008) colour-blind-safe palette, each with its own dash and marker so that the
  // lines also read in greyscale
  var STYLES = [
    {color: "#0072B2", dash: "", marker: "circle"},
    {color: "#D55E00", dash: "7 3", marker: "square"},
    {color: "#009E73", dash: "2 3", marker: "triangle"},
    {color: "#CC79A7", dash: "9 3 2 3", marker: "diamond"},
    {color: "#E69F00", dash: "4 2", marker: "cross"},
    {color: "#56B4E9", dash: "1 2", marker: "circle"},
    {color: "#000000", dash: "12 4", marker: "square"}
  ];
  var W = 560, H = 300, M = {l: 64, r: 14, t: 30, b: 42};

  // a quantized block of the payload: value = q × scale (nested scales: one per curve)
  function decode(block) {
    function dec(q, s) {
      if (Array.isArray(s)) { return q.map(function (x, i) { return dec(x, s[i]); }); }
      if (Array.isArray(q)) { return q.map(function (x) { return dec(x, s); }); }
      return q === null ? NaN : q * s;
    }
    return dec(block.q, block.scale);
  }
  function esc(t) {
    return String(t).replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;").replace(/"/g, "&quot;").replace(/'/g, "&#39;");
  }
  function fmt(v) {
    if (v === null || v === undefined || !isFinite(v)) { return "—"; }
    if (v === 0) { return "0"; }
    return String(Number(v.toPrecision(4)));
  }
  function unitText(u) { return (u && u !== "1") ? u : ""; }
  function withUnit(v, u) { var t = unitText(u); return fmt(v) + (t ? " " + t : ""); }
  function axisLabel(label, u) { var t = unitText(u); return label + (t ? " (" + t + ")" : ""); }
  function flat(a) { return [].concat.apply([], a.map(function (x) { return Array.isArray(x) ? flat(x) : [x]; })); }
  function extent(values) {
    var lo = Infinity, hi = -Infinity;
    values.forEach(function (v) { if (isFinite(v)) { if (v < lo) { lo = v; } if (v > hi) { hi = v; } } });
    if (!isFinite(lo)) { lo = 0; hi = 1; }
    if (lo === hi) { lo -= 1; hi += 1; }
    return [lo, hi];
  }
  function niceTicks(lo, hi, n) {
    var span = hi - lo, step = Math.pow(10, Math.floor(Math.log10(span / n)));
    var err = span / n / step;
    if (err >= 7.5) { step *= 10; } else if (err >= 3.5) { step *= 5; } else if (err >= 1.5) { step *= 2; }
    var ticks = [], t = Math.ceil(lo / step) * step;
    for (; t <= hi + step * 1e-9; t += step) { ticks.push(Math.abs(t) < step * 1e-9 ? 0 : t); }
    return ticks;
  }
  function niceDomain(lo, hi) {
    var pad = (hi - lo) * 0.04;
    lo -= pad; hi += pad;
    var t = niceTicks(lo, hi, 5), step = t.length > 1 ? t[1] - t[0] : (hi - lo);
    return [Math.floor(lo / step) * step, Math.ceil(hi / step) * step];
  }
  function markerPath(kind, x, y, r) {
    if (kind === "square") { return "M" + (x - r) + "," + (y - r) + "h" + 2 * r + "v" + 2 * r + "h" + (-2 * r) + "z"; }
    if (kind === "triangle") { return "M" + x + "," + (y - r * 1.2) + "L" + (x + r * 1.1) + "," + (y + r * 0.9) + "L" + (x - r * 1.1) + "," + (y + r * 0.9) + "z"; }
    if (kind === "diamond") { return "M" + x + "," + (y - r * 1.3) + "L" + (x + r) + "," + y + "L" + x + "," + (y + r * 1.3) + "L" + (x - r) + "," + y + "z"; }
    if (kind === "cross") { return "M" + (x - r) + "," + (y - r) + "L" + (x + r) + "," + (y + r) + "M" + (x - r) + "," + (y + r) + "L" + (x + r) + "," + (y - r); }
    if (kind === "star") {
      var p = "";
      for (var i = 0; i < 10; i++) {
        var a = Math.PI / 2 + i * Math.PI / 5, rr = i % 2 ? r * 0.45 : r;
        p += (i ? "L" : "M") + (x + rr * Math.cos(a)).toFixed(2) + "," + (y - rr * Math.sin(a)).toFixed(2);
      }
      return p + "z";
    }
    return "M" + (x - r) + "," + y + "a" + r + "," + r + " 0 1,0 " + 2 * r + ",0a" + r + "," + r + " 0 1,0 " + (-2 * r) + ",0";
  }

  // ------------------------------------------------------------------ state
  var muscles = D.muscles.map(function (m, i) { return {name: m.name, label: m.label, style: STYLES[i % STYLES.length]}; });
  var cycleSeries = D.cycle_series.map(function (s) { return {meta: s, values: decode(s)}; });
  var jointSeries = D.joint_series.map(function (s) { return {meta: s, values: decode(s)}; });
  var target = D.target_hip_moment ? decode(D.target_hip_moment) : null;
  var energy = {
    stiffness: D.energy.stiffness,
    total: decode(D.energy.total_metabolic_energy),
    perMuscle: decode(D.energy.metabolic_energy),
    change: decode(D.energy.metabolic_change_percent),
    feasible: decode(D.energy.feasible_fraction),
    units: D.energy.total_metabolic_energy.units
  };
  var R = window.exotendonReport = {
    data: D,
    state: {index: D.initial_index, muscles: {}, theta: null, designCell: null},
    plotted: {},
    charts: {},
    decode: decode
  };
  muscles.forEach(function (m) { R.state.muscles[m.name] = true; });
  var stiffnessUnits = D.stiffness_units;

  // ------------------------------------------------------------------ the line chart
  function Chart(id, opts) {
    this.id = id;
    this.opts = opts;
    var box = document.createElement("div");
    box.className = "chart";
    box.id = "chart-" + id;
    var titleId = "title-" + id, descId = "desc-" + id, tableId = "table-" + id;
    box.innerHTML = "<h3 id='" + titleId + "'>" + esc(opts.title) + "</h3>" +
      (opts.caption ? "<p class='caption'>" + esc(opts.caption) + "</p>" : "") +
      "<svg xmlns='" + NS + "' viewBox='0 0 " + W + " " + H + "' role='img' aria-labelledby='" + titleId +
      "' aria-describedby='" + descId + "'" + (opts.focusable ? " tabindex='0'" : "") + "></svg>" +
      "<div class='tooltip' role='status' aria-live='off'></div>" +
      "<details><summary id='" + descId + "'>Data table (text alternative)</summary><table id='" + tableId +
      "'></table></details>";
    opts.parent.appendChild(box);
    this.box = box;
    this.svg = box.querySelector("svg");
    this.tip = box.querySelector(".tooltip");
    this.table = box.querySelector("table");
    this.summary = box.querySelector("summary");
    var self = this;
    this.svg.addEventListener("mousemove", function (ev) { self.hover(ev); });
    this.svg.addEventListener("mouseleave", function () { self.tip.style.display = "none"; self.clearHover(); });
    if (opts.onclick) { this.svg.addEventListener("click", function (ev) { opts.onclick(self.xAt(ev), ev); }); }
    R.charts[id] = this;
  }
  Chart.prototype.sx = function (x) {
    return M.l + (x - this.xd[0]) / (this.xd[1] - this.xd[0]) * (W - M.l - M.r);
  };
  Chart.prototype.sy = function (y) {
    return H - M.b - (y - this.yd[0]) / (this.yd[1] - this.yd[0]) * (H - M.t - M.b);
  };
  Chart.prototype.xAt = function (ev) {
    var r = this.svg.getBoundingClientRect();
    var px = (ev.clientX - r.left) / r.width * W;
    return this.xd[0] + (px - M.l) / (W - M.l - M.r) * (this.xd[1] - this.xd[0]);
  };
  // series: [{key, label, units, values, style, width, markers}]; xs shared
  Chart.prototype.draw = function (xs, series, extras) {
    extras = extras || {};
    var o = this.opts;
    this.xs = xs;
    this.series = series;
    this.xd = o.xDomain || [xs[0], xs[xs.length - 1]];
    this.yd = extras.yDomain || o.yDomain;
    var self = this, out = [];
    out.push("<g class='grid'>");
    var xt = o.xTicks || niceTicks(this.xd[0], this.xd[1], 6), yt = niceTicks(this.yd[0], this.yd[1], 5);
    yt.forEach(function (t) { out.push("<line x1='" + M.l + "' x2='" + (W - M.r) + "' y1='" + self.sy(t).toFixed(2) + "' y2='" + self.sy(t).toFixed(2) + "'/>"); });
    out.push("</g>");
    if (o.window) {
      var x0 = this.sx(o.window[0]), x1 = this.sx(o.window[1]);
      out.push("<rect class='window' x='" + x0.toFixed(2) + "' y='" + M.t + "' width='" + (x1 - x0).toFixed(2) + "' height='" + (H - M.t - M.b) + "'><title>" +
        o.window[0] + "–" + o.window[1] + " % gait cycle (the window Luo et al. 2022 analyse)</title></rect>");
      out.push("<text class='window-label' x='" + ((x0 + x1) / 2).toFixed(1) + "' y='" + (M.t + 10) + "' text-anchor='middle'>" + o.window[0] + "–" + o.window[1] + " %</text>");
    }
    if (this.yd[0] < 0 && this.yd[1] > 0) {
      out.push("<line x1='" + M.l + "' x2='" + (W - M.r) + "' y1='" + this.sy(0).toFixed(2) + "' y2='" + this.sy(0).toFixed(2) + "' stroke='#888' stroke-width='0.8'/>");
    }
    // axes
    out.push("<g class='axis'><path fill='none' d='M" + M.l + "," + M.t + "V" + (H - M.b) + "H" + (W - M.r) + "'/>");
    xt.forEach(function (t) {
      var x = self.sx(t).toFixed(2);
      out.push("<line x1='" + x + "' x2='" + x + "' y1='" + (H - M.b) + "' y2='" + (H - M.b + 4) + "'/><text x='" + x + "' y='" + (H - M.b + 16) + "' text-anchor='middle'>" + fmt(t) + "</text>");
    });
    yt.forEach(function (t) {
      var y = self.sy(t).toFixed(2);
      out.push("<line x1='" + (M.l - 4) + "' x2='" + M.l + "' y1='" + y + "' y2='" + y + "'/><text x='" + (M.l - 6) + "' y='" + y + "' dy='0.32em' text-anchor='end'>" + fmt(t) + "</text>");
    });
    out.push("<text x='" + ((M.l + W - M.r) / 2) + "' y='" + (H - 6) + "' text-anchor='middle'>" + esc(o.xLabel) + "</text>");
    out.push("<text transform='translate(13," + ((M.t + H - M.b) / 2) + ") rotate(-90)' text-anchor='middle'>" + esc(o.yLabel) + "</text></g>");
    if (extras.marker !== undefined) {
      var mx = this.sx(extras.marker).toFixed(2);
      out.push("<line class='stiffness-marker' data-x='" + extras.marker + "' x1='" + mx + "' x2='" + mx + "' y1='" + M.t + "' y2='" + (H - M.b) + "'/>");
    }
    // lines
    var plotted = {};
    series.forEach(function (s, si) {
      var d = "", pen = false;
      s.values.forEach(function (v, i) {
        if (!isFinite(v)) { pen = false; return; }
        d += (pen ? "L" : "M") + self.sx(xs[i]).toFixed(2) + "," + self.sy(v).toFixed(2);
        pen = true;
      });
      var st = s.style;
      out.push("<path class='series' data-series='" + esc(s.key) + "' fill='none' stroke='" + st.color + "' stroke-width='" + (s.width || 1.8) +
        "' stroke-dasharray='" + st.dash + "' stroke-linejoin='round' d='" + d + "'><title>" + esc(s.label) + "</title></path>");
      if (s.markers !== false) {
        var every = Math.max(1, Math.round(xs.length / 8)), off = Math.round(every * si / Math.max(1, series.length));
        var mk = "";
        for (var i = off; i < xs.length; i += every) {
          if (isFinite(s.values[i])) { mk += markerPath(st.marker, self.sx(xs[i]), self.sy(s.values[i]), 3.2); }
        }
        out.push("<path class='marker' fill='" + (st.marker === "cross" ? "none" : "#fff") + "' stroke='" + st.color + "' stroke-width='1.3' d='" + mk + "'/>");
      }
      plotted[s.key] = s.values.slice();
    });
    (extras.points || []).forEach(function (p) {
      if (!isFinite(p.y)) { return; }
      out.push("<path class='point' data-series='" + esc(p.key || "") + "' fill='" + (p.fill || "#fff") + "' stroke='" + (p.stroke || "#000") +
        "' stroke-width='" + (p.width || 1.4) + "' d='" + markerPath(p.marker || "circle", self.sx(p.x), self.sy(p.y), p.r || 4.5) + "'><title>" + esc(p.label || "") + "</title></path>");
    });
    // legend
    out.push("<g class='legend'>");
    var lx = M.l + 6, ly = 12;
    series.concat(extras.legendExtra || []).forEach(function (s) {
      var st = s.style, w = 34 + s.label.length * 6.3;
      if (lx + w > W - M.r) { lx = M.l + 6; ly += 13; }
      out.push("<line x1='" + lx + "' x2='" + (lx + 20) + "' y1='" + ly + "' y2='" + ly + "' stroke='" + st.color + "' stroke-width='2' stroke-dasharray='" + st.dash + "'/>");
      out.push("<path fill='#fff' stroke='" + st.color + "' d='" + markerPath(st.marker, lx + 10, ly, 3) + "'/>");
      out.push("<text x='" + (lx + 24) + "' y='" + ly + "' dy='0.32em'>" + esc(s.label) + "</text>");
      lx += w;
    });
    out.push("</g><line class='hover-line' x1='0' x2='0' y1='" + M.t + "' y2='" + (H - M.b) + "' stroke='#000' stroke-width='0.8' visibility='hidden'/>");
    this.svg.innerHTML = out.join("");
    // the scale, for reading the plotted data back from the SVG
    var a = this.svg.dataset;
    a.x0 = this.xd[0]; a.x1 = this.xd[1]; a.y0 = this.yd[0]; a.y1 = this.yd[1];
    a.px0 = this.sx(this.xd[0]); a.px1 = this.sx(this.xd[1]); a.py0 = this.sy(this.yd[0]); a.py1 = this.sy(this.yd[1]);
    R.plotted[this.id] = {x: xs.slice(), series: plotted};
    this.writeTable(xs, series, extras.tableCaption || "");
  };
  Chart.prototype.writeTable = function (xs, series, caption) {
    var o = this.opts, head = "<caption>" + esc(caption) + "</caption><thead><tr><th scope='col'>" + esc(axisLabel(o.xName, o.xUnits)) + "</th>";
    series.forEach(function (s) { head += "<th scope='col' data-series='" + esc(s.key) + "'>" + esc(axisLabel(s.label, s.units)) + "</th>"; });
    var rows = [];
    for (var i = 0; i < xs.length; i++) {
      var r = "<tr><th scope='row'>" + fmt(xs[i]) + "</th>";
      series.forEach(function (s) { r += "<td class='num'>" + fmt(s.values[i]) + "</td>"; });
      rows.push(r + "</tr>");
    }
    this.table.innerHTML = head + "</tr></thead><tbody>" + rows.join("") + "</tbody>";
    this.summary.textContent = "Data table (text alternative)" + (caption ? ": " + caption : "");
  };
  Chart.prototype.clearHover = function () {
    var l = this.svg.querySelector(".hover-line");
    if (l) { l.setAttribute("visibility", "hidden"); }
  };
  Chart.prototype.hover = function (ev) {
    if (!this.xs) { return; }
    var x = this.xAt(ev), xs = this.xs, best = 0;
    for (var i = 1; i < xs.length; i++) { if (Math.abs(xs[i] - x) < Math.abs(xs[best] - x)) { best = i; } }
    if (x < this.xd[0] || x > this.xd[1]) { this.tip.style.display = "none"; this.clearHover(); return; }
    var o = this.opts, html = "<b>" + esc(o.xName) + " = " + esc(withUnit(xs[best], o.xUnits)) + "</b>";
    this.series.forEach(function (s) { html += "<br>" + esc(s.label) + ": " + esc(withUnit(s.values[best], s.units)); });
    this.tip.innerHTML = html;
    this.tip.style.display = "block";
    var bx = this.box.getBoundingClientRect();
    var left = ev.clientX - bx.left + 14, top = ev.clientY - bx.top + 10;
    if (left + this.tip.offsetWidth > bx.width) { left = ev.clientX - bx.left - this.tip.offsetWidth - 14; }
    this.tip.style.left = left + "px";
    this.tip.style.top = top + "px";
    var l = this.svg.querySelector(".hover-line"), px = this.sx(xs[best]);
    l.setAttribute("x1", px); l.setAttribute("x2", px); l.setAttribute("visibility", "visible");
  };

  // ------------------------------------------------------------------ page
  var charts = document.getElementById("charts");
  var slider = document.getElementById("stiffness");
  var output = document.getElementById("stiffness-value");
  var summaryLine = document.getElementById("selection-summary");
  var K = D.stiffness.length;
  slider.min = 0; slider.max = K - 1; slider.step = 1;

  function visible() { return muscles.filter(function (m) { return R.state.muscles[m.name]; }); }
  function jLabel(j) { return "J = " + fmt(j) + " " + stiffnessUnits; }

  var cycleCharts = cycleSeries.map(function (cs) {
    var yd = niceDomain.apply(null, extent(flat(cs.values)));
    return {cs: cs, chart: new Chart(cs.meta.name, {
      parent: charts, title: cs.meta.label, caption: cs.meta.long_name, xLabel: "Gait cycle (%)", xName: "gait cycle", xUnits: D.cycle_units,
      yLabel: axisLabel(cs.meta.label.replace(/ \(.*\)$/, ""), cs.meta.units), yDomain: yd, window: D.window_percent, xDomain: [0, 100],
      include: cs.meta.name === "activation" ? [0, 1] : [0],
      xTicks: [0, 20, 40, 60, 80, 100]
    })};
  });
  var jointChart = null;
  if (jointSeries.length) {
    var jointValues = flat(jointSeries.map(function (s) { return flat(s.values); })).concat(target || []);
    jointChart = new Chart("joint_moment", {
      parent: charts, title: "Assistance and biological hip moment",
      caption: "biological = measured (target) − assistance; flexion +", xLabel: "Gait cycle (%)", xName: "gait cycle",
      xUnits: D.cycle_units, yLabel: axisLabel("Hip moment", jointSeries[0].meta.units),
      yDomain: niceDomain.apply(null, extent(jointValues)), window: D.window_percent, xDomain: [0, 100], xTicks: [0, 20, 40, 60, 80, 100],
      include: [0]
    });
  }
  var energyChart = new Chart("energy", {
    parent: charts, title: "Metabolic energy per cycle vs stiffness",
    caption: "total of the hip muscles and each muscle; ★ the continuous optimum J*, dashed line the selected stiffness; open rings: some samples infeasible",
    xLabel: "EET stiffness J (" + stiffnessUnits + ")", xName: "J", xUnits: stiffnessUnits,
    yLabel: axisLabel("Metabolic energy per cycle", energy.units),
    yDomain: niceDomain(0, extent(energy.total)[1]), focusable: true,
    onclick: function (x) { R.choose(nearestIndex(x)); }
  });

  function nearestIndex(j) {
    var best = 0;
    for (var i = 1; i < K; i++) { if (Math.abs(D.stiffness[i] - j) < Math.abs(D.stiffness[best] - j)) { best = i; } }
    return best;
  }

  // y axes: fitted to what is drawn at the selected stiffness, or fixed over the whole grid
  function domainOf(chart, series) {
    if (R.state.fixedAxes) { return chart.opts.yDomain; }
    var v = flat(series.map(function (s) { return s.values; }));
    return niceDomain.apply(null, extent(v.concat(chart.opts.include || [])));
  }

  function drawCycle() {
    var k = R.state.index, j = D.stiffness[k], vis = visible();
    cycleCharts.forEach(function (c) {
      var u = c.cs.meta.units;
      var ss = vis.map(function (m) {
        var mi = muscles.indexOf(m);
        return {key: m.name, label: m.label, units: u, values: c.cs.values[k][mi], style: m.style};
      });
      c.chart.draw(D.cycle, ss, {tableCaption: c.cs.meta.label + " at " + jLabel(j), yDomain: domainOf(c.chart, ss)});
    });
    if (jointChart) {
      var s = [];
      var jStyles = [{color: "#0072B2", dash: "7 3", marker: "circle"}, {color: "#D55E00", dash: "", marker: "square"}];
      jointSeries.forEach(function (js, i) {
        s.push({key: js.meta.name, label: js.meta.label, units: js.meta.units, values: js.values[k], style: jStyles[i % 2]});
      });
      if (target) {
        s.push({key: "target_hip_moment", label: "Measured (target)", units: D.target_hip_moment.units, values: target,
                style: {color: "#555555", dash: "2 3", marker: "triangle"}, width: 1.3});
      }
      jointChart.draw(D.cycle, s, {tableCaption: "hip moments at " + jLabel(j), yDomain: domainOf(jointChart, s)});
    }
    var es = [{key: "total", label: "Total", units: energy.units, values: energy.total, style: {color: "#000000", dash: "", marker: "star"}, width: 2.4, markers: false}];
    vis.forEach(function (m) {
      var mi = muscles.indexOf(m);
      es.push({key: m.name, label: m.label, units: energy.units, values: energy.perMuscle.map(function (row) { return row[mi]; }), style: m.style, markers: false});
    });
    var full = energy.stiffness.indexOf(j), pts = [];
    es.forEach(function (s) { pts.push({key: s.key, x: j, y: s.values[full], marker: s.key === "total" ? "circle" : s.style.marker, stroke: s.style.color, fill: s.style.color, r: 3.6, label: s.label + " at " + jLabel(j)}); });
    energy.stiffness.forEach(function (jj, i) {
      if (energy.feasible[i] < 1 - 1e-9) { pts.push({x: jj, y: energy.total[i], marker: "circle", fill: "none", stroke: "#777", r: 1.8, width: 0.8, label: "infeasible samples at " + jLabel(jj)}); }
    });
    if (D.optimum && isFinite(D.optimum.stiffness)) {
      pts.push({key: "optimum", x: D.optimum.stiffness, y: D.optimum.energy, marker: "star", fill: "#E69F00", stroke: "#000", r: 8,
                label: "optimum J* = " + fmt(D.optimum.stiffness) + " " + stiffnessUnits});
    }
    var rows = es.map(function (s) { return {key: s.key, label: s.label, units: s.units, values: [s.values[full]], style: s.style}; });
    energyChart.draw(energy.stiffness, es, {marker: j, points: pts, tableCaption: ""});
    energyChart.writeTable([j], rows, "metabolic energy per cycle at " + jLabel(j));
    // the selection
    slider.value = k;
    var text = jLabel(j);
    slider.setAttribute("aria-valuetext", text);
    output.textContent = text;
    var t = energy.total[full], ch = energy.change[full], fe = energy.feasible[full];
    var line = "At " + text + ": total metabolic energy " + withUnit(t, energy.units) + " per cycle (" + (ch >= 0 ? "+" : "") + fmt(ch) +
      " % vs J = 0), feasible samples " + fmt(100 * fe) + " %.";
    if (R.state.designCell) {
      var c = R.state.designCell;
      line += " Design map cell J = " + fmt(c.j) + ", θe = " + fmt(c.theta) + "°: " + fmt(c.change) + " %" +
        (c.theta !== D.engagement_angle_deg ? " (the curves are of the sweep at θe = " + fmt(D.engagement_angle_deg) + "°)" : "") + ".";
    }
    summaryLine.textContent = line;
    if (heat) { heat.draw(); }
  }

  function setIndex(k) {
    k = Math.max(0, Math.min(K - 1, Math.round(k)));
    R.state.index = k;
    drawCycle();
  }
  R.setIndex = setIndex;
  R.setMuscle = function (name, on) {
    R.state.muscles[name] = !!on;
    var box = document.querySelector("input[data-muscle='" + name + "']");
    if (box) { box.checked = !!on; }
    drawCycle();
  };

  // muscle toggles
  var toggles = document.getElementById("muscle-toggles");
  muscles.forEach(function (m) {
    var lab = document.createElement("label");
    lab.className = "toggle";
    lab.innerHTML = "<input type='checkbox' checked data-muscle='" + esc(m.name) + "'>" +
      "<svg width='30' height='12' aria-hidden='true'><line x1='1' x2='29' y1='6' y2='6' stroke='" + m.style.color + "' stroke-width='2.2' stroke-dasharray='" +
      m.style.dash + "'/><path fill='#fff' stroke='" + m.style.color + "' d='" + markerPath(m.style.marker, 15, 6, 3.2) + "'/></svg>" + esc(m.label);
    lab.querySelector("input").addEventListener("change", function (ev) { R.setMuscle(m.name, ev.target.checked); });
    toggles.appendChild(lab);
  });
  var fixed = document.getElementById("fixed-axes");
  R.state.fixedAxes = fixed ? fixed.checked : false;
  if (fixed) { fixed.addEventListener("change", function () { R.state.fixedAxes = fixed.checked; drawCycle(); }); }
  // a stiffness chosen elsewhere than on the design map leaves the map's cell unless it is the same J
  function choose(k) {
    var c = R.state.designCell;
    if (c && nearestIndex(c.j) !== Math.max(0, Math.min(K - 1, k))) { R.state.designCell = null; }
    setIndex(k);
  }
  R.choose = choose;
  slider.addEventListener("input", function () { choose(Number(slider.value)); });
  document.getElementById("prev").addEventListener("click", function () { choose(R.state.index - 1); });
  document.getElementById("next").addEventListener("click", function () { choose(R.state.index + 1); });
  document.getElementById("to-optimum").addEventListener("click", function () { choose(D.initial_index); });
  energyChart.svg.addEventListener("keydown", function (ev) {
    var step = {ArrowRight: 1, ArrowUp: 1, ArrowLeft: -1, ArrowDown: -1}[ev.key];
    if (step) { choose(R.state.index + step); ev.preventDefault(); }
  });

  // ------------------------------------------------------------------ calibration fit (static)
  if (D.calibration) {
    var cal = D.calibration, fitBox = document.getElementById("fit-charts");
    if (fitBox) {
      var mh = decode(cal.measured_hip_moment), mm = decode(cal.model_hip_moment);
      var fit = new Chart("calibration_hip_moment", {
        parent: fitBox, title: "Calibration: hip moment, model vs measured", xLabel: "Gait cycle (%)", xName: "gait cycle", xUnits: "%",
        yLabel: axisLabel("Hip moment", cal.measured_hip_moment.units), yDomain: niceDomain.apply(null, extent(mh.concat(mm))),
        window: D.window_percent, xDomain: [0, 100], xTicks: [0, 20, 40, 60, 80, 100]
      });
      fit.draw(cal.cycle, [
        {key: "measured_hip_moment", label: "Measured", units: cal.measured_hip_moment.units, values: mh, style: {color: "#000000", dash: "", marker: "circle"}},
        {key: "model_hip_moment", label: "Model (J = 0)", units: cal.model_hip_moment.units, values: mm, style: {color: "#D55E00", dash: "7 3", marker: "square"}}
      ], {tableCaption: "calibration hip moment"});
      var act = decode(cal.activation), test = decode(cal.test_activation);
      cal.muscles.forEach(function (name, i) {
        var m = muscles.filter(function (x) { return x.name === name; })[0] || {label: name, style: STYLES[i % STYLES.length]};
        var c = new Chart("calibration_activation_" + name, {
          parent: fitBox, title: "Calibration: activation of the " + m.label.toLowerCase(), xLabel: "Gait cycle (%)", xName: "gait cycle", xUnits: "%",
          yLabel: "Activation", yDomain: niceDomain.apply(null, extent(act[i].concat(test[i]).concat([0, 1]))), window: D.window_percent,
          xDomain: [0, 100], xTicks: [0, 20, 40, 60, 80, 100]
        });
        c.draw(cal.cycle, [
          {key: "activation", label: "Model activation", units: "1", values: act[i], style: m.style},
          {key: "test_activation", label: "Test activation", units: "1", values: test[i], style: {color: "#000000", dash: "2 2", marker: "cross"}, width: 1.3}
        ], {tableCaption: "calibration activation, " + m.label.toLowerCase()});
      });
    }
  }

  // ------------------------------------------------------------------ design map heat map
  var heat = null;
  if (D.design) {
    var dm = D.design, hbox = document.getElementById("design-map");
    var change = decode(dm.metabolic_change_percent), infeasible = dm.infeasible_fraction ? decode(dm.infeasible_fraction) : null;
    var all = flat(change).filter(isFinite), low = Math.min.apply(null, all.concat([0])), high = Math.max.apply(null, all.concat([0]));
    var cap = low < 0 ? Math.max(Math.min(high, 5 * Math.abs(low)), 1e-3) : Math.max(high, 1e-3);
    // diverging blue (saving) – white – orange (cost), after ColorBrewer PuOr: colour-blind safe;
    // saving cells also carry a dot, so that the sign reads in greyscale
    var NEG = [33, 102, 172], POS = [179, 88, 6];
    var colour = function (v) {
      if (!isFinite(v)) { return "#ccc"; }
      var t = v < 0 ? Math.min(1, v / (low || -1)) : Math.min(1, v / cap), c = v < 0 ? NEG : POS;
      return "rgb(" + c.map(function (x) { return Math.round(255 + (x - 255) * Math.pow(t, 0.8)); }).join(",") + ")";
    };
    var nT = dm.engagement_angle_deg.length, nJ = dm.stiffness.length;
    heat = {
      svg: null,
      draw: function () {
        var w = 560, h = 320, m = {l: 64, r: 90, t: 14, b: 42}, cw = (w - m.l - m.r) / nJ, ch = (h - m.t - m.b) / nT, out = [];
        var js = dm.stiffness, ts = dm.engagement_angle_deg;
        for (var ti = 0; ti < nT; ti++) {
          for (var ji = 0; ji < nJ; ji++) {
            var v = change[ti][ji], x = m.l + ji * cw, y = h - m.b - (ti + 1) * ch;
            out.push("<rect class='cell' data-j='" + js[ji] + "' data-theta='" + ts[ti] + "' data-ti='" + ti + "' data-ji='" + ji + "' x='" + x.toFixed(2) + "' y='" + y.toFixed(2) +
              "' width='" + (cw + 0.3).toFixed(2) + "' height='" + (ch + 0.3).toFixed(2) + "' fill='" + colour(v) + "'/>");
            if (v < 0 && cw > 2.5 && ch > 2.5) { out.push("<circle cx='" + (x + cw / 2).toFixed(2) + "' cy='" + (y + ch / 2).toFixed(2) + "' r='" + Math.min(1.2, cw / 4, ch / 4).toFixed(2) + "' fill='#fff' pointer-events='none'/>"); }
          }
        }
        var sel = R.state.designCell, jSel = D.stiffness[R.state.index];
        var jx = m.l + (js.indexOf(nearestOf(js, jSel)) + 0.5) * cw;
        out.push("<line class='stiffness-marker' x1='" + jx.toFixed(2) + "' x2='" + jx.toFixed(2) + "' y1='" + m.t + "' y2='" + (h - m.b) + "' pointer-events='none'/>");
        if (sel) { out.push("<rect class='selected' fill='none' stroke='#000' stroke-width='2' x='" + (m.l + sel.ji * cw).toFixed(2) + "' y='" + (h - m.b - (sel.ti + 1) * ch).toFixed(2) + "' width='" + cw.toFixed(2) + "' height='" + ch.toFixed(2) + "' pointer-events='none'/>"); }
        if (dm.optimum && dm.optimum.engagement_angle_deg !== null) {
          var oj = js.indexOf(nearestOf(js, dm.optimum.stiffness)), ot = ts.indexOf(nearestOf(ts, dm.optimum.engagement_angle_deg));
          out.push("<path fill='#E69F00' stroke='#000' pointer-events='none' d='" + markerPath("star", m.l + (oj + 0.5) * cw, h - m.b - (ot + 0.5) * ch, 8) + "'><title>map optimum</title></path>");
        }
        out.push("<g class='axis'><path fill='none' d='M" + m.l + "," + m.t + "V" + (h - m.b) + "H" + (w - m.r) + "'/>");
        niceTicks(js[0], js[nJ - 1], 6).forEach(function (t) {
          var x = m.l + (t - js[0]) / ((js[nJ - 1] - js[0]) || 1) * (nJ - 1) * cw + cw / 2;
          out.push("<text x='" + x.toFixed(1) + "' y='" + (h - m.b + 16) + "' text-anchor='middle'>" + fmt(t) + "</text>");
        });
        niceTicks(ts[0], ts[nT - 1], 5).forEach(function (t) {
          var y = h - m.b - ((t - ts[0]) / ((ts[nT - 1] - ts[0]) || 1) * (nT - 1) + 0.5) * ch;
          out.push("<text x='" + (m.l - 6) + "' y='" + y.toFixed(1) + "' dy='0.32em' text-anchor='end'>" + fmt(t) + "</text>");
        });
        out.push("<text x='" + ((m.l + w - m.r) / 2) + "' y='" + (h - 6) + "' text-anchor='middle'>EET stiffness J (" + esc(stiffnessUnits) + ")</text>");
        out.push("<text transform='translate(13," + ((m.t + h - m.b) / 2) + ") rotate(-90)' text-anchor='middle'>Engagement angle θe (°)</text></g>");
        // colour bar
        var bx = w - m.r + 18, steps = 24;
        for (var i = 0; i < steps; i++) {
          var v2 = high > 0 || low < 0 ? (low < 0 ? low + (cap - low) * i / (steps - 1) : cap * i / (steps - 1)) : 0;
          var yy = h - m.b - (i + 1) * (h - m.t - m.b) / steps;
          out.push("<rect x='" + bx + "' y='" + yy.toFixed(2) + "' width='14' height='" + ((h - m.t - m.b) / steps + 0.4).toFixed(2) + "' fill='" + colour(v2) + "'/>");
        }
        out.push("<g class='axis'><text x='" + (bx + 18) + "' y='" + (h - m.b) + "'>" + fmt(low < 0 ? low : 0) + " %</text><text x='" + (bx + 18) + "' y='" + (m.t + 8) + "'>" +
          (high > cap ? "≥ " : "") + fmt(cap) + " %</text></g>");
        heat.svg.innerHTML = out.join("");
        // text alternative: the map's column at the selected stiffness
        var jcol = js.indexOf(nearestOf(js, jSel)), rows = [];
        for (var t2 = 0; t2 < nT; t2++) {
          rows.push("<tr><th scope='row'>" + fmt(ts[t2]) + "</th><td class='num'>" + fmt(change[t2][jcol]) + "</td>" +
            (infeasible ? "<td class='num'>" + fmt(100 * infeasible[t2][jcol]) + "</td>" : "") + "</tr>");
        }
        heat.table.innerHTML = "<caption>design map at J = " + fmt(js[jcol]) + " " + esc(stiffnessUnits) + "</caption><thead><tr><th scope='col'>engagement angle θe (°)</th>" +
          "<th scope='col'>metabolic change vs J = 0 (%)</th>" + (infeasible ? "<th scope='col'>infeasible samples (%)</th>" : "") + "</tr></thead><tbody>" + rows.join("") + "</tbody>";
        R.plotted.design_map = {stiffness: js[jcol], change: change.map(function (r) { return r[jcol]; })};
        heat.summary.textContent = "Data table (text alternative): design map at J = " + fmt(js[jcol]) + " " + stiffnessUnits;
      }
    };
    var nearestOf = function (arr, v) { return arr.reduce(function (a, b) { return Math.abs(b - v) < Math.abs(a - v) ? b : a; }, arr[0]); };
    hbox.innerHTML = "<h3 id='title-design'>Metabolic change vs J = 0 over stiffness × engagement angle (" + esc(dm.redistribution) + " redistribution)</h3>" +
      "<p class='caption'>blue = saving (cells marked with a dot), orange = cost; ★ the map's optimum; click a cell (or focus the map and use the arrow keys) to set the stiffness and engagement angle</p>" +
      "<div class='chart'><svg viewBox='0 0 560 320' role='img' tabindex='0' aria-labelledby='title-design' aria-describedby='desc-design'></svg><div class='tooltip'></div>" +
      "<details><summary id='desc-design'>Data table (text alternative)</summary><table id='table-design'></table></details></div>";
    heat.svg = hbox.querySelector("svg");
    heat.table = hbox.querySelector("table");
    heat.summary = hbox.querySelector("summary");
    var htip = hbox.querySelector(".tooltip"), hchart = hbox.querySelector(".chart");
    var pick = function (ti, ji) {
      ti = Math.max(0, Math.min(nT - 1, ti)); ji = Math.max(0, Math.min(nJ - 1, ji));
      R.state.theta = dm.engagement_angle_deg[ti];
      R.state.designCell = {ti: ti, ji: ji, j: dm.stiffness[ji], theta: dm.engagement_angle_deg[ti], change: change[ti][ji]};
      setIndex(nearestIndex(dm.stiffness[ji]));
    };
    heat.svg.addEventListener("click", function (ev) {
      var t = ev.target;
      if (t.classList.contains("cell")) { pick(Number(t.dataset.ti), Number(t.dataset.ji)); }
    });
    heat.svg.addEventListener("keydown", function (ev) {
      var c = R.state.designCell || {ti: 0, ji: 0};
      var d = {ArrowRight: [0, 1], ArrowLeft: [0, -1], ArrowUp: [1, 0], ArrowDown: [-1, 0]}[ev.key];
      if (d) { pick(c.ti + d[0], c.ji + d[1]); ev.preventDefault(); }
    });
    heat.svg.addEventListener("mousemove", function (ev) {
      var t = ev.target;
      if (!t.classList.contains("cell")) { htip.style.display = "none"; return; }
      var ti = Number(t.dataset.ti), ji = Number(t.dataset.ji), b = hchart.getBoundingClientRect();
      htip.innerHTML = "<b>J = " + esc(withUnit(dm.stiffness[ji], stiffnessUnits)) + ", θe = " + fmt(dm.engagement_angle_deg[ti]) + "°</b><br>metabolic change: " +
        fmt(change[ti][ji]) + " %" + (infeasible ? "<br>infeasible samples: " + fmt(100 * infeasible[ti][ji]) + " %" : "");
      htip.style.display = "block";
      htip.style.left = (ev.clientX - b.left + 14) + "px";
      htip.style.top = (ev.clientY - b.top + 10) + "px";
    });
    heat.svg.addEventListener("mouseleave", function () { htip.style.display = "none"; });
  }

  setIndex(D.initial_index);
  document.documentElement.dataset.ready = "1";
})();
