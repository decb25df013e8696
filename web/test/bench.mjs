// node web/test/bench.mjs DIR [STEPS] [FROM]: loads DIR/index.html in headless Chromium (WebGL on
// SwiftShader) and prints how long it took until the first frame was drawn and how many frames
// per second scrubbing the slider gives (STEPS frames from frame FROM, default 0: one frame
// further per key press, each drawn before the next), with the grains shown and with only the
// crushes. scripts/viewer-bench runs it.
import { readdirSync, readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { join } from 'node:path';

import { launch } from './browser.mjs';

const [dir, stepsArg, fromArg] = process.argv.slice(2);
if (!dir) { console.error('usage: node bench.mjs DIR [STEPS] [FROM]'); process.exit(2); }
const steps = Number(stepsArg ?? 40), from = Number(fromArg ?? 0);

// CPU seconds used by a process and all its descendants (the GPU process renders): on a machine
// shared with other jobs, a figure that wall-clock time is not.
function cpuSeconds(root) {
  const procs = new Map();
  for (const d of readdirSync('/proc')) {
    if (!/^\d+$/.test(d)) continue;
    try {
      const stat = readFileSync(`/proc/${d}/stat`, "utf8");
      const f = stat.slice(stat.lastIndexOf(")") + 2).split(" ");
      procs.set(Number(d), { ppid: Number(f[1]), ticks: Number(f[11]) + Number(f[12]) });
    } catch { /* gone meanwhile */ }
  }
  const inTree = (pid) => { for (let p = pid; p > 1; p = procs.get(p)?.ppid ?? 0) if (p === root) return true; return false; };
  let ticks = 0;
  for (const [pid, p] of procs) if (inTree(pid)) ticks += p.ticks;
  return ticks / 100;  // USER_HZ
}
const browser = await launch(process.env.BENCH_SIZE ? { width: +process.env.BENCH_SIZE.split("x")[0], height: +process.env.BENCH_SIZE.split("x")[1] } : {});
try {
  const t0 = Date.now(), cpu0 = cpuSeconds(browser.pid);
  await browser.open(pathToFileURL(join(dir, 'index.html')).href, { timeoutMs: 300000, all: false });
  const s = await browser.state(), firstMs = Date.now() - t0, cpu1 = cpuSeconds(browser.pid);
  await browser.loaded({ timeoutMs: 300000 });
  console.log(`load: the first frame drawn after ${firstMs} ms (${s.loadMs} ms by the page's clock, ` +
              `${(cpu1 - cpu0).toFixed(1)} s of Chromium's CPU time), all ${s.loading === undefined ? '' : Number(s.loading) + 1} ` +
              `snapshots after ${Date.now() - t0} ms (${(cpuSeconds(browser.pid) - cpu0).toFixed(1)} s CPU); ` +
              `${s.frames} frames, ${s.grainsShown} grains in the first`);
  const scrub = async (label) => {
    await browser.evaluate(`(() => { const s = document.getElementById('frame'); s.value = ${from};
      s.dispatchEvent(new Event('input')); s.focus(); })()`);
    await browser.drawn();
    let update = 0;
    const t = Date.now(), cpu = cpuSeconds(browser.pid);
    for (let i = 0; i < steps; ++i) {
      await browser.key('ArrowRight', 'ArrowRight', 39);
      await browser.drawn();
      update += Number((await browser.state()).updateMs);
    }
    const ms = (Date.now() - t) / steps, cpuMs = 1000 * (cpuSeconds(browser.pid) - cpu) / steps, st = await browser.state();
    console.log(`scrub, ${label}: ${(1000 / ms).toFixed(1)} frames/s (${ms.toFixed(0)} ms a frame, ${cpuMs.toFixed(0)} ms of ` +
                `Chromium's CPU time a frame, of which ${(update / steps).toFixed(1)} ms refilling the instances); ` +
                `${st.grainsShown} grains and ${st.crushesShown} crushes at frame ${st.frame}`);
  };
  await browser.key('End', 'End', 35);
  await scrub('all grains');
  for (const id of ['#show-intact', '#show-changed']) await browser.click(id);
  await scrub('crush sites only');
} finally {
  await browser.close();
}
