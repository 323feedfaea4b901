// twincar's report page: draws every channel's time and frequency plots from the page's own
// data with uPlot (inlined before this script), links the time axes of all channels (drag to
// zoom, wheel to zoom, shift-drag to pan, double-click to reset), and shows both builds and
// their difference under the cursor. The plotted samples are a display decimation (every peak
// kept); traces.csv holds the samples.
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("twincar-data").textContent);
  document.documentElement.classList.add("live");

  // An encoded array: offset o, step s, little-endian u16 codes in base64, 65535 a gap.
  function decode(e) {
    if (!e) return null;
    const b = atob(e.d);
    const out = new Array(b.length / 2);
    for (let i = 0; i < out.length; i++) {
      const q = b.charCodeAt(2 * i) | (b.charCodeAt(2 * i + 1) << 8);
      const v = e.o + q * e.s;
      out[i] = q === 65535 ? null : v;
    }
    return out;
  }

  function sig(v, digits) {
    if (v == null) return "–";
    if (v === 0) return "0";
    const a = Math.abs(v);
    return a >= 1e-3 && a < 1e5 ? String(+v.toPrecision(digits)) : v.toExponential(digits - 1);
  }

  const styles = [
    { stroke: "#1f77b4", width: 1.5 },
    { stroke: "#d62728", width: 1.5, dash: [6, 3] },
  ];
  const diffStyle = { stroke: "#444", width: 1 };
  let plotWidth = 0;
  const measure = () => { plotWidth = Math.max(320, Math.min(1100, document.body.clientWidth - 20)); };
  const width = () => plotWidth;
  measure();
  const timePlots = [];
  const allPlots = [];
  let linking = false;

  // Every time plot follows the x range of the one the user zoomed.
  function linkX(u) {
    if (linking) return;
    linking = true;
    const { min, max } = u.scales.x;
    shared = { min, max };
    for (const p of timePlots) if (p !== u) p.setScale("x", { min, max });
    linking = false;
  }

  // Wheel zooms the x axis about the cursor, shift-drag pans it.
  function wheelAndPan(u) {
    u.over.addEventListener("wheel", (e) => {
      e.preventDefault();
      const { min, max } = u.scales.x;
      const at = u.posToVal(e.offsetX, "x");
      const k = e.deltaY < 0 ? 0.8 : 1.25;
      u.setScale("x", { min: at - (at - min) * k, max: at + (max - at) * k });
    }, { passive: false });
    u.over.addEventListener("mousedown", (e) => {
      if (!e.shiftKey) return;
      e.preventDefault();
      e.stopPropagation();
      const x0 = e.clientX, { min, max } = u.scales.x;
      const perPx = (max - min) / u.bbox.width * devicePixelRatio;
      const move = (m) => {
        const dx = (m.clientX - x0) * perPx;
        u.setScale("x", { min: min - dx, max: max - dx });
      };
      const up = () => {
        document.removeEventListener("mousemove", move);
        document.removeEventListener("mouseup", up);
      };
      document.addEventListener("mousemove", move);
      document.addEventListener("mouseup", up);
    }, true);
  }

  const x = decode(data.x);
  let shared = null;

  // A channel's plots are drawn when its section nears the viewport (54 plots at once took
  // 1.8 s in headless Chromium), and all of them before printing.
  function draw(ch, el) {
    const unit = ch.unit ? " [" + ch.unit + "]" : "";
    const ys = ch.ys.map((e) => decode(e));
    const builds = data.builds.map((name, i) => Object.assign(
      { label: name, value: (u, v) => sig(v, ch.digits) + unit }, styles[i]));
    const timeOpts = (height, series, yLabel) => ({
      width: width(), height,
      cursor: { sync: { key: "twincar-time" }, drag: { x: true, y: false } },
      scales: { x: { time: false } },
      axes: [{ label: "time [s]" }, { label: yLabel, size: 70 }],
      series: [{ label: "time [s]", value: (u, v) => sig(v, 6) }].concat(series),
      hooks: { setScale: [(u, key) => { if (key === "x") linkX(u); }], ready: [wheelAndPan] },
    });
    const top = new uPlot(timeOpts(240, builds.slice(0, ys.length > 1 && data.builds.length > 1 ? 2 : 1),
      ch.name + unit), [x].concat(ys.slice(0, data.builds.length)), el.querySelector(".time"));
    timePlots.push(top);
    allPlots.push(top);
    if (shared) top.setScale("x", shared);
    if (ch.ys.length > data.builds.length) {
      const diff = new uPlot(timeOpts(170, [Object.assign({
        label: data.builds[1] + " − " + data.builds[0],
        value: (u, v) => sig(v, ch.digits) + unit,
      }, diffStyle)], "difference" + unit), [x, ys[ys.length - 1]], el.querySelector(".diff"));
      timePlots.push(diff);
      allPlots.push(diff);
      if (shared) diff.setScale("x", shared);
    }
    if (ch.psd) {
      const f = decode(ch.psd.f);
      // log10 of each PSD on a linear axis labelled in decades: spectra span 20 decades and
      // more (1e-26 m²/Hz at 100 Hz), below what uPlot's log axis ticks.
      const psds = ch.psd.ys.map((e) => decode(e));
      const labels = data.builds.concat(psds.length > data.builds.length
        ? [data.builds[1] + " − " + data.builds[0]] : []);
      const pUnit = !ch.unit ? " [1/Hz]" : /^[A-Za-z]+$/.test(ch.unit) ? " [" + ch.unit + "²/Hz]"
        : " [(" + ch.unit + ")²/Hz]";
      allPlots.push(new uPlot({
        width: width(), height: 220,
        cursor: { drag: { x: true, y: false } },
        scales: { x: { time: false, distr: 3, log: 10 } },
        axes: [{ label: "frequency [Hz]" }, {
          label: "PSD" + pUnit, size: 70, incrs: [1, 2, 5, 10, 20],
          values: (u, splits) => splits.map((v) => "1e" + v),
        }],
        series: [{ label: "frequency [Hz]", value: (u, v) => sig(v, 4) }].concat(psds.map((_, i) =>
          Object.assign({ label: labels[i], value: (u, v) => (v == null ? "–" : sig(Math.pow(10, v), 3)) + pUnit },
            i < styles.length && i < data.builds.length ? styles[i] : diffStyle))),
      }, [f].concat(psds), el.querySelector(".psd")));
    }
  }

  const waiting = new Map();
  for (const ch of data.channels) {
    const el = document.getElementById("live-" + ch.name);
    if (el) waiting.set(el, ch);
  }
  function drawAll() {
    for (const [el, ch] of waiting) draw(ch, el);
    waiting.clear();
  }
  const observer = new IntersectionObserver((entries) => {
    for (const e of entries) {
      if (!e.isIntersecting || !waiting.has(e.target)) continue;
      draw(waiting.get(e.target), e.target);
      waiting.delete(e.target);
      observer.unobserve(e.target);
    }
  }, { rootMargin: "400px" });
  for (const el of waiting.keys()) observer.observe(el);
  window.addEventListener("beforeprint", drawAll);
  window.addEventListener("resize", () => {
    measure();
    for (const p of allPlots) p.setSize({ width: width(), height: p.height });
  });
  // For the browser test and the curious: the plots, and that they are drawn.
  window.twincar = { timePlots, allPlots, drawAll, ready: true };
})();
