// The viewer of a small run with crushes and bond breaks (tests/scenes/viewer-bonded.toml), in a
// real browser (headless Chromium, WebGL on SwiftShader). ctest (tests/CMakeLists.txt) runs
// dem-sim and dem-replay --html first and passes DEM_VIEWER_LOG (the log) and DEM_VIEWER_PAGE
// (the page's directory).
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { pathToFileURL } from 'node:url';
import { join } from 'node:path';
import { after, before, test } from 'node:test';

import { decodePng, launch } from './browser.mjs';

const log = process.env.DEM_VIEWER_LOG, dir = process.env.DEM_VIEWER_PAGE;
if (!log || !dir) throw new Error('DEM_VIEWER_LOG and DEM_VIEWER_PAGE must name the log and the page directory');
const url = pathToFileURL(join(dir, 'index.html')).href;
const sql = (q) => Number(execFileSync('sqlite3', ['-readonly', log, q], { encoding: 'utf8' }).trim());

// One page for all the tests (each load creates a WebGL context on SwiftShader, seconds on a
// busy machine); each test leaves it at the last frame with every filter open.
let browser;
before(async () => {
  browser = await launch();
  await browser.open(url + '?frame=last');
});
after(async () => { await browser?.close(); });

// Share of the 3-D view's pixels within `tol` of colour `rgb`.
async function share(rgb, tol = 10) {
  const view = await browser.centre('#view canvas');
  const png = decodePng(await browser.screenshot());
  let hits = 0, all = 0;
  for (let y = 0; y < png.height; ++y)
    for (let x = Math.ceil(view.left); x < Math.floor(view.left + view.width); ++x) {
      const o = (y * png.width + x) * png.channels;
      ++all;
      if (Math.abs(png.pixels[o] - rgb[0]) <= tol && Math.abs(png.pixels[o + 1] - rgb[1]) <= tol &&
          Math.abs(png.pixels[o + 2] - rgb[2]) <= tol) ++hits;
    }
  return hits / all;
}
const rgbOf = (hex) => [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));

test('the last frame shows every crush and bond break of the log', async () => {
  const crushes = sql("select count(*) from events where kind = 'crush'");
  const breaks = sql("select count(*) from events where kind = 'bond_break'");
  assert.ok(crushes > 0, 'the test run must crush grains');
  assert.ok(breaks > 0, 'the test run must break bonds');
  const s = await browser.state();
  assert.equal(Number(s.frame), Number(s.frames) - 1);
  assert.equal(Number(s.crushesShown), crushes);
  assert.equal(Number(s.crushesTotal), crushes);
  assert.equal(Number(s.bondBreaksShown), breaks);
  // the live grains of the last frame, with the slab filter open: those of the log's last step
  const lastStep = sql('select max(step) from snapshots');
  assert.equal(Number(s.grainsShown), sql(`select count(*) from snapshot_particles where step = ${lastStep}`));
  assert.deepEqual(browser.exceptions, []);
});

test('dragging the slider moves the strain and the crushes and bond breaks shown with it', async () => {
  const end = await browser.state();
  const slider = await browser.centre('#frame');
  // press on the thumb at the right end, drag it to the middle of the track
  await browser.mouse('mousePressed', slider.left + slider.width - 4, slider.y);
  await browser.mouse('mouseMoved', slider.left + slider.width * 0.75, slider.y);
  await browser.mouse('mouseMoved', slider.x, slider.y);
  await browser.mouse('mouseReleased', slider.x, slider.y);
  await browser.drawn();
  const mid = await browser.state();
  assert.ok(Number(mid.frame) > 0 && Number(mid.frame) < Number(end.frame), `frame ${mid.frame} of ${end.frames}`);
  assert.ok(Number(mid.strain) < Number(end.strain), `strain ${mid.strain} after the drag, ${end.strain} before`);
  // the crushes and bond breaks shown are those logged up to the frame's step
  const step = await browser.evaluate('DEM_RUN.meta.frames.step[Number(document.body.dataset.frame)]');
  assert.equal(Number(mid.crushesShown), sql(`select count(*) from events where kind = 'crush' and step <= ${step}`));
  assert.equal(Number(mid.bondBreaksShown), sql(`select count(*) from events where kind = 'bond_break' and step <= ${step}`));
  await browser.key('Home', 'Home', 36);  // the slider keeps the focus
  await browser.drawn();
  const first = await browser.state();
  assert.equal(Number(first.frame), 0);
  assert.equal(Number(first.strain), 0);
  assert.equal(Number(first.crushesShown), 0);
  await browser.key('End', 'End', 35);
  await browser.drawn();
  assert.equal((await browser.state()).frame, end.frame);
});

test('the screenshot shows the sample, and the crush sites in their colour', async () => {
  const bg = rgbOf((await browser.state()).background);
  const background = await share(bg, 3);
  assert.ok(background < 0.9, `${(100 * background).toFixed(1)} % of the view is background: blank`);
  assert.ok(background > 0.2, `${(100 * background).toFixed(1)} % of the view is background: the sample should not fill it`);
  // with the grains hidden, only the markers (and the box, platens, band) remain
  await browser.click('#show-intact');
  await browser.click('#show-changed');
  await browser.click('#show-bond');
  await browser.drawn();
  const s = await browser.state();
  assert.equal(Number(s.grainsShown), 0);
  const red = await share(rgbOf('#d62728'), 60);
  assert.ok(red > 0.0005, `crush colour on ${(100 * red).toFixed(3)} % of the view`);
  for (const id of ['#show-intact', '#show-changed', '#show-bond']) await browser.click(id);
  await browser.drawn();
});

test('the height slab hides what lies outside it', async () => {
  const all = await browser.state();
  // drag the lower limit of the slab to the middle: the lower half goes
  const lo = await browser.centre('#slab-lo');
  await browser.mouse('mousePressed', lo.left + 3, lo.y);
  await browser.mouse('mouseMoved', lo.x, lo.y);
  await browser.mouse('mouseReleased', lo.x, lo.y);
  await browser.drawn();
  const upper = await browser.state();
  const H0 = await browser.evaluate('DEM_RUN.meta.H0');
  const zCut = Number(await browser.evaluate("document.getElementById('slab-lo').value")) / 1e3;
  assert.ok(zCut > 0.3 * H0 && zCut < 0.7 * H0, `slab from ${zCut} m`);
  // positions reach the page as 16-bit codes: an event within one code step of the cut may fall either side
  const dz = await browser.evaluate('DEM_RUN.meta.quantum.z.step');
  for (const [kind, shown] of [['crush', upper.crushesShown], ['bond_break', upper.bondBreaksShown]]) {
    const inside = sql(`select count(*) from events where kind = '${kind}' and z >= ${zCut + dz}`);
    const near = sql(`select count(*) from events where kind = '${kind}' and z >= ${zCut - dz}`);
    assert.ok(Number(shown) >= inside && Number(shown) <= near, `${shown} ${kind} events shown above z = ${zCut} m, ${inside}-${near} logged`);
    assert.ok(inside > 0 && inside < sql(`select count(*) from events where kind = '${kind}'`), `${inside} ${kind} events above the cut`);
  }
  assert.ok(Number(upper.grainsShown) < Number(all.grainsShown));
  await browser.click('#slab-all');
  await browser.drawn();
  assert.equal((await browser.state()).grainsShown, all.grainsShown);
});
