// twincar's report page: draws every channel's time and frequency plots with uPlot (loaded
// before this script) from its builds' traces (each build's script in the scenario's builds/
// folder, stored in window.twincarBuilds) and the page's own difference data; links the time
// axes of all channels (drag to zoom, wheel to zoom, shift-drag to pan, double-click to reset),
// and shows both builds and their difference under the cursor. The plotted samples are a display
// decimation (every peak kept); traces.csv holds the samples.
(async function () {
  "use strict";
  const data = JSON.parse(document.getElementById("twincar-data").textContent);
  document.documentElement.classList.add("live");

  // A file's packed codes: base64 of a zlib stream of the low bytes then the high bytes of each
  // code's difference from the one before (mod 2^16); an array is offset o, step s, n codes from
  // index i, 65535 a gap.
  async function unpack(packed) {
    const bin = atob(packed), z = new Uint8Array(bin.length);
    for (let k = 0; k < bin.length; k++) z[k] = bin.charCodeAt(k);
    const inflated = new Blob([z]).stream().pipeThrough(new DecompressionStream("deflate"));
    const planes = new Uint8Array(await new Response(inflated).arrayBuffer());
    const half = planes.length / 2, codes = new Uint16Array(half);
    for (let k = 0; k < half; k++) codes[k] = planes[k] | (planes[half + k] << 8);
    return codes;
  }
  function decoder(codes) {
    return (e) => {
      if (!e) return null;
      const out = new Array(e.n);
      let q = 0;
      for (let k = 0; k < e.n; k++) {
        q = (q + codes[e.i + k]) & 65535;
        out[k] = q === 65535 ? null : e.o + q * e.s;
      }
      return out;
    };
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

  // Each build's traces, unpacked once; a page lacking one is an error the console shows.
  const builds = await Promise.all(data.builds.map(async (name) => {
    const b = window.twincarBuilds && window.twincarBuilds[name];
    if (!b) throw new Error("twincar: the traces of build " + name + " did not load");
    const decode = decoder(await unpack(b.codes));
    return { x: decode(b.x), f: decode(b.f), channels: b.channels, decode };
  }));
  const decode = decoder(await unpack(data.codes));
  // The builds' traces on one x: the scenario's builds share a grid, so their abscissae are the
  // same and the join only guards the general case.
  const same = (a, b) => a.length === b.length && a.every((v, i) => v === b[i]);
  function aligned(tables) {
    return tables.every((t) => same(t[0], tables[0][0]))
      ? [tables[0][0]].concat(...tables.map((t) => t.slice(1)))
      : uPlot.join(tables);
  }
  const x = decode(data.x);
  const f = decode(data.f);
  let shared = null;

  // A channel's plots are drawn when its section nears the viewport (54 plots at once took
  // 1.8 s in headless Chromium), and all of them before printing.
  function draw(ch, el) {
    const unit = ch.unit ? " [" + ch.unit + "]" : "";
    const traces = builds.map((b) => b.channels[ch.name]);
    if (traces.some((t) => !t)) return;
    const value = (u, v) => sig(v, ch.digits) + unit;
    const series = data.builds.map((name, i) => Object.assign({ label: name, value, spanGaps: true }, styles[i]));
    const timeOpts = (height, series, yLabel) => ({
      width: width(), height,
      cursor: { sync: { key: "twincar-time" }, drag: { x: true, y: false } },
      scales: { x: { time: false } },
      axes: [{ label: "time [s]" }, { label: yLabel, size: 70 }],
      series: [{ label: "time [s]", value: (u, v) => sig(v, 6) }].concat(series),
      hooks: { setScale: [(u, key) => { if (key === "x") linkX(u); }], ready: [wheelAndPan] },
    });
    const top = new uPlot(timeOpts(240, series, ch.name + unit),
      aligned(builds.map((b, i) => [b.x, b.decode(traces[i].y)])), el.querySelector(".time"));
    timePlots.push(top);
    allPlots.push(top);
    if (shared) top.setScale("x", shared);
    const diffLabel = data.builds[1] + " − " + data.builds[0];
    if (ch.diff) {
      const diff = new uPlot(timeOpts(170, [Object.assign({ label: diffLabel, value }, diffStyle)],
        "difference" + unit), [x, decode(ch.diff.y)], el.querySelector(".diff"));
      timePlots.push(diff);
      allPlots.push(diff);
      if (shared) diff.setScale("x", shared);
    }
    // log10 of each PSD on a linear axis labelled in decades: spectra span 20 decades and more
    // (1e-26 m²/Hz at 100 Hz), below what uPlot's log axis ticks.
    const spectra = [], labels = [], looks = [];
    traces.forEach((t, i) => {
      if (t.psd) { spectra.push([builds[i].f, builds[i].decode(t.psd)]); labels.push(data.builds[i]); looks.push(styles[i]); }
    });
    if (ch.diff && ch.diff.psd) { spectra.push([f, decode(ch.diff.psd)]); labels.push(diffLabel); looks.push(diffStyle); }
    if (spectra.length) {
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
        series: [{ label: "frequency [Hz]", value: (u, v) => sig(v, 4) }].concat(labels.map((label, i) =>
          Object.assign({ label, spanGaps: true,
            value: (u, v) => (v == null ? "–" : sig(Math.pow(10, v), 3)) + pUnit }, looks[i]))),
      }, aligned(spectra), el.querySelector(".psd")));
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
