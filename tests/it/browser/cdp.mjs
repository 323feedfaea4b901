// Drives headless Chromium over the DevTools protocol (on a pipe: --remote-debugging-pipe, no
// port, no npm package) through the pages of a twincar report, for tests/it/browser.rs.
//
// usage: node cdp.mjs <chromium> <report folder> <screenshot folder>
// Prints one JSON object: per page its console errors, the requests that left the file system,
// its links that do not resolve, the load-to-interactive time, and the zoom-link check.
import { spawn } from "node:child_process";
import { mkdtempSync, writeFileSync, existsSync, readdirSync, statSync } from "node:fs";
import { tmpdir } from "node:os";
import { join, resolve, dirname } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

const [browser, reportDir, shotsDir] = process.argv.slice(2);
const profile = mkdtempSync(join(tmpdir(), "twincar-chromium-"));
const chrome = spawn(browser, [
  "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
  "--disable-background-networking", "--disable-component-update", "--disable-sync",
  "--user-data-dir=" + profile, "--remote-debugging-pipe", "--window-size=1280,900",
  "about:blank",
], { stdio: ["ignore", "ignore", "pipe", "pipe", "pipe"] });
let stderr = "";
chrome.stderr.on("data", (d) => { stderr += d; });

let nextId = 1;
const pending = new Map();
const listeners = [];
let buffer = "";
chrome.stdio[4].on("data", (chunk) => {
  buffer += chunk.toString("utf8");
  let end;
  while ((end = buffer.indexOf("\0")) >= 0) {
    const msg = JSON.parse(buffer.slice(0, end));
    buffer = buffer.slice(end + 1);
    if (msg.id && pending.has(msg.id)) {
      const { ok, fail } = pending.get(msg.id);
      pending.delete(msg.id);
      msg.error ? fail(new Error(JSON.stringify(msg.error))) : ok(msg.result);
    } else {
      for (const l of listeners) l(msg);
    }
  }
});
function send(method, params = {}, sessionId) {
  const id = nextId++;
  if (process.env.CDP_DEBUG) process.stderr.write("send " + method + " " + JSON.stringify(params).slice(0, 80) + "\n");
  chrome.stdio[3].write(JSON.stringify({ id, method, params, sessionId }) + "\0");
  return new Promise((ok, fail) => pending.set(id, { ok, fail }));
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function pages(dir) {
  const out = [];
  for (const name of readdirSync(dir)) {
    const p = join(dir, name);
    if (statSync(p).isDirectory()) out.push(...pages(p));
    else if (name.endsWith(".html")) out.push(p);
  }
  return out.sort();
}

async function visit(path, shot) {
  if (process.env.CDP_DEBUG) process.stderr.write("visit " + path + "\n");
  const { targetId } = await send("Target.createTarget", { url: "about:blank" });
  const { sessionId } = await send("Target.attachToTarget", { targetId, flatten: true });
  const errors = [], remote = [];
  let loaded = null;
  const listener = (msg) => {
    if (msg.sessionId !== sessionId) return;
    const p = msg.params;
    if (msg.method === "Runtime.exceptionThrown") errors.push(p.exceptionDetails.exception?.description || p.exceptionDetails.text);
    if (msg.method === "Runtime.consoleAPICalled" && (p.type === "error" || p.type === "assert"))
      errors.push(p.args.map((a) => a.value ?? a.description).join(" "));
    if (msg.method === "Log.entryAdded" && p.entry.level === "error") errors.push(p.entry.text + " " + (p.entry.url || ""));
    if (msg.method === "Network.requestWillBeSent" && !/^(file|data|about|blob):/.test(p.request.url)) remote.push(p.request.url);
    if (msg.method === "Page.loadEventFired") loaded = true;
  };
  listeners.push(listener);
  for (const d of ["Runtime", "Log", "Network", "Page"]) await send(d + ".enable", {}, sessionId);
  await send("Emulation.setDeviceMetricsOverride", { width: 1280, height: 900, deviceScaleFactor: 1, mobile: false }, sessionId);
  const url = pathToFileURL(path).href;
  const start = Date.now();
  await send("Page.navigate", { url }, sessionId);
  while (!loaded && Date.now() - start < 20000) await sleep(5);
  // Interactive: the page script has drawn every plot (window.twincar.ready), or an index page.
  const evaluate = async (expression) =>
    (await send("Runtime.evaluate", { expression, returnByValue: true, awaitPromise: true }, sessionId)).result.value;
  const ready = `location.href === ${JSON.stringify(url)} && document.readyState === "complete" && (!!(window.twincar && window.twincar.ready) || !document.getElementById("twincar-data"))`;
  while (Date.now() - start < 20000 && !(await evaluate(ready))) await sleep(5);
  const interactiveMs = Date.now() - start;
  // Timing inside the page: navigation start to the end of the page's script.
  const pageMs = await evaluate("performance.now()");
  const links = await evaluate("[...document.querySelectorAll('a[href]')].map(a => a.getAttribute('href'))");
  const broken = [];
  for (const href of links) {
    if (href.startsWith("#")) {
      if (!(await evaluate(`!!document.getElementById(${JSON.stringify(decodeURIComponent(href.slice(1)))})`))) broken.push(href);
    } else if (/^[a-z]+:/.test(href)) {
      broken.push(href + " (leaves the report)");
    } else if (!existsSync(resolve(dirname(path), decodeURIComponent(href.split("#")[0])))) {
      broken.push(href);
    }
  }
  // Zoom the first channel's time plot to its middle tenth: every other time plot must follow,
  // those drawn before and those drawn later (scrolled to), and a double-click's reset too.
  const zoom = await evaluate(`(async () => {
    const t = window.twincar; if (!t) return null;
    const tick = () => new Promise(r => setTimeout(r, 50));
    document.querySelector("section[id^=ch-]").scrollIntoView();
    for (let k = 0; k < 100 && !t.timePlots.length; k++) await tick();
    const a = t.timePlots[0]; if (!a) return { plots: 0 };
    const { min, max } = a.scales.x;
    const lo = min + 0.45 * (max - min), hi = min + 0.55 * (max - min);
    a.setScale("x", { min: lo, max: hi });
    await tick();
    const on = p => Math.abs(p.scales.x.min - lo) < 1e-9 && Math.abs(p.scales.x.max - hi) < 1e-9;
    const drawnFirst = t.timePlots.length, linkedFirst = t.timePlots.every(on);
    // Scrolled to the end, the plots not yet drawn are; when all were drawn already (empty
    // sections all lie in the observer's margin) there is nothing to wait for: waiting out the
    // 5 s took 6 s of the 7 s a page.
    const expected = document.querySelectorAll(".chart .time, .chart .diff").length;
    window.scrollTo(0, document.body.scrollHeight);
    for (let k = 0; k < 100 && t.timePlots.length === drawnFirst && drawnFirst < expected; k++) await tick();
    const drawnAfterScroll = t.timePlots.length;
    const start = performance.now();
    t.drawAll();
    const drawAllMs = performance.now() - start;
    await tick();
    const linked = linkedFirst && t.timePlots.every(on);
    return { plots: t.timePlots.length, allPlots: t.allPlots.length, drawnFirst, drawnAfterScroll,
             linked, drawAllMs, range: [lo, hi], last: [t.timePlots.at(-1).scales.x.min, t.timePlots.at(-1).scales.x.max] };
  })()`);
  // The index: type into its filter box and click its headings as a user does (real input
  // events), then read which rows show and in what order.
  let index = null;
  if (await evaluate("!!document.getElementById('index')")) {
    const rowsNow = `[...document.getElementById('index').rows].slice(1)`;
    const click = async (selector) => {
      const r = await evaluate(`(() => { const b = document.querySelector(${JSON.stringify(selector)}).getBoundingClientRect(); return [b.x + b.width / 2, b.y + b.height / 2]; })()`);
      for (const type of ["mousePressed", "mouseReleased"])
        await send("Input.dispatchMouseEvent", { type, x: r[0], y: r[1], button: "left", clickCount: 1 }, sessionId);
    };
    await click("#filter");
    await send("Input.insertText", { text: "iso8608" }, sessionId);
    const filter = await evaluate(`(() => { const rows = ${rowsNow};
      return { rows: rows.length,
               shown: rows.filter(r => r.style.display !== 'none').map(r => r.cells[0].textContent),
               matching: rows.filter(r => r.textContent.toLowerCase().includes('iso8608')).length }; })()`);
    await evaluate("(() => { const f = document.getElementById('filter'); f.value = ''; f.dispatchEvent(new Event('input')); })()");
    // The worst-NRMSE column (a number in data-v) and the scenario column (text).
    const column = (i) => `${rowsNow}.map(r => { const c = r.cells[${i}]; return c.dataset.v !== undefined ? parseFloat(c.dataset.v) : c.textContent.trim(); })`;
    const heading = (i) => `#index tr:first-child th:nth-child(${i + 1})`;
    const nrmse = 5;
    await click(heading(nrmse));
    const up = await evaluate(column(nrmse));
    await click(heading(nrmse));
    const down = await evaluate(column(nrmse));
    await click(heading(0));
    const names = await evaluate(column(0));
    // In the order a person reads text (the browser's collation), each name after the one above.
    const namesInOrder = names.every((n, i) => i === 0 || names[i - 1].localeCompare(n) <= 0);
    index = { filter, up, down, names, namesInOrder, headings: await evaluate("[...document.querySelectorAll('#index th')].map(t => t.textContent)") };
  }
  if (shot) {
    if (zoom && zoom.plots) await evaluate(`(async () => {
      const a = window.twincar.timePlots[0];
      a.setScale("x", { min: a.data[0][0], max: a.data[0].at(-1) });
      document.querySelector("section[id^=ch-]").scrollIntoView();
      await new Promise(r => setTimeout(r, 100));
    })()`);
    const { data } = await send("Page.captureScreenshot", { format: "png" }, sessionId);
    writeFileSync(join(shotsDir, shot), Buffer.from(data, "base64"));
  }
  listeners.splice(listeners.indexOf(listener), 1);
  await send("Target.closeTarget", { targetId });
  return { page: path, errors, remote, broken, interactiveMs, pageMs, zoom, index };
}

let result;
try {
  const all = pages(reportDir);
  const results = [];
  let shotReport = false;
  for (const p of all) {
    let shot = null;
    if (p === join(reportDir, "index.html")) shot = "index.png";
    else if (!shotReport && p.endsWith("report.html")) { shot = "report.png"; shotReport = true; }
    results.push(await visit(p, shot));
  }
  result = { pages: results };
} catch (e) {
  result = { failure: String(e.stack || e), stderr };
}
process.stdout.write(JSON.stringify(result) + "\n");
chrome.kill("SIGTERM");
process.exit(0);
