// Drives Debian's Chromium headless through the DevTools protocol over a pipe
// (--remote-debugging-pipe: NUL-terminated JSON on fds 3 and 4), so the browser tests and the
// frame-rate measurement need node's built-ins only. WebGL runs on SwiftShader (no GPU here).
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { inflateSync } from 'node:zlib';

export async function launch({ width = 1280, height = 800 } = {}) {
  const exe = process.env.CHROMIUM || 'chromium';
  const profile = mkdtempSync(join(tmpdir(), 'dem-viewer-chromium-'));
  const proc = spawn(exe, [
    '--headless', '--no-sandbox', '--remote-debugging-pipe', `--user-data-dir=${profile}`,
    '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
    '--no-first-run', '--no-default-browser-check', '--disable-extensions', `--window-size=${width},${height}`,
    'about:blank',
  ], { stdio: ['ignore', 'ignore', 'pipe', 'pipe', 'pipe'] });
  let stderr = '';
  proc.stderr.on('data', (d) => { stderr = (stderr + d).slice(-4000); });
  const pending = new Map();
  const listeners = [];
  let nextId = 1, buffered = '';
  proc.stdio[4].on('data', (chunk) => {
    buffered += chunk.toString('utf8');
    let end;
    while ((end = buffered.indexOf('\0')) >= 0) {
      const msg = JSON.parse(buffered.slice(0, end));
      buffered = buffered.slice(end + 1);
      if (msg.id && pending.has(msg.id)) {
        const { resolve, reject, method } = pending.get(msg.id);
        pending.delete(msg.id);
        if (msg.error) reject(new Error(`${method}: ${msg.error.message}`));
        else resolve(msg.result);
      } else for (const l of listeners) l(msg);
    }
  });
  const exited = new Promise((resolve) => proc.on('exit', resolve));
  exited.then(() => {
    for (const { reject } of pending.values()) reject(new Error(`chromium exited: ${stderr}`));
  });
  const send = (method, params = {}, sessionId) => new Promise((resolve, reject) => {
    const id = nextId++;
    pending.set(id, { resolve, reject, method });
    proc.stdio[3].write(JSON.stringify({ id, method, params, ...(sessionId ? { sessionId } : {}) }) + '\0');
  });
  const { targetId } = await send('Target.createTarget', { url: 'about:blank' });
  const { sessionId } = await send('Target.attachToTarget', { targetId, flatten: true });
  const page = (method, params) => send(method, params, sessionId);
  await page('Page.enable');
  await page('Runtime.enable');
  await page('Emulation.setDeviceMetricsOverride', { width, height, deviceScaleFactor: 1, mobile: false });
  const exceptions = [];
  listeners.push((m) => {
    if (m.sessionId === sessionId && m.method === 'Runtime.exceptionThrown')
      exceptions.push(m.params.exceptionDetails.exception?.description ?? m.params.exceptionDetails.text);
  });

  const evaluate = async (expression) => {
    const r = await page('Runtime.evaluate', { expression, awaitPromise: true, returnByValue: true });
    if (r.exceptionDetails) throw new Error(`${expression}: ${r.exceptionDetails.exception?.description ?? r.exceptionDetails.text}`);
    return r.result.value;
  };
  return {
    exceptions,
    evaluate,
    pid: proc.pid,
    // Navigates and waits until the page is ready (see loaded).
    async open(url, options) {
      await page('Page.navigate', { url });
      return this.loaded(options);
    },
    // Waits until the first frame is drawn and, with `all`, every snapshot loaded; returns the ms.
    async loaded({ timeoutMs = 60000, all = true } = {}) {
      const t0 = Date.now();
      for (;;) {
        const s = await evaluate('({...document.body?.dataset})');
        if (s.error) throw new Error(`the page says: ${s.error}`);
        if (s.ready && (!all || s.loading === '0')) return Date.now() - t0;
        if (Date.now() - t0 > timeoutMs) throw new Error(`the page was not ready after ${timeoutMs} ms; exceptions: ${exceptions.join('; ')}`);
        await new Promise((r) => setTimeout(r, 50));
      }
    },
    state: () => evaluate('({...document.body.dataset})'),
    // The centre of an element's box, in CSS pixels.
    async centre(selector) {
      return evaluate(`(() => { const r = document.querySelector(${JSON.stringify(selector)}).getBoundingClientRect();
        return {x: r.left + r.width / 2, y: r.top + r.height / 2, left: r.left, width: r.width}; })()`);
    },
    async mouse(type, x, y) {
      await page('Input.dispatchMouseEvent', { type, x, y, button: 'left', buttons: type === 'mouseReleased' ? 0 : 1, clickCount: 1 });
    },
    async key(key, code, keyCode) {
      for (const type of ['keyDown', 'keyUp'])
        await page('Input.dispatchKeyEvent', { type, key, code, windowsVirtualKeyCode: keyCode });
    },
    async click(selector) {
      const c = await this.centre(selector);
      await this.mouse('mousePressed', c.x, c.y);
      await this.mouse('mouseReleased', c.x, c.y);
    },
    // Resolves after the page has drawn what the last input asked for (two animation frames).
    drawn: () => evaluate('new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => r(1))))'),
    async screenshot() {
      const { data } = await page('Page.captureScreenshot', { format: 'png' });
      return Buffer.from(data, 'base64');
    },
    async close() {
      try { await send('Browser.close'); } catch { /* it may be gone already */ }
      await Promise.race([exited, new Promise((r) => setTimeout(r, 5000))]);
      if (proc.exitCode === null) proc.kill('SIGKILL');
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

// An 8-bit RGB or RGBA PNG (what Chromium writes) as {width, height, channels, pixels}.
export function decodePng(buf) {
  if (buf.readUInt32BE(0) !== 0x89504e47) throw new Error('not a PNG');
  let off = 8, width = 0, height = 0, channels = 0;
  const idat = [];
  while (off < buf.length) {
    const len = buf.readUInt32BE(off), type = buf.toString('ascii', off + 4, off + 8);
    const body = buf.subarray(off + 8, off + 8 + len);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0); height = body.readUInt32BE(4);
      const depth = body[8], colourType = body[9], interlace = body[12];
      if (depth !== 8 || interlace !== 0 || (colourType !== 2 && colourType !== 6))
        throw new Error(`unsupported PNG: depth ${depth}, colour type ${colourType}, interlace ${interlace}`);
      channels = colourType === 6 ? 4 : 3;
    } else if (type === 'IDAT') idat.push(body);
    off += 12 + len;
  }
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels, px = Buffer.alloc(stride * height);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)], line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; ++x) {
      const a = x >= channels ? px[y * stride + x - channels] : 0, b = y ? px[(y - 1) * stride + x] : 0;
      const c = x >= channels && y ? px[(y - 1) * stride + x - channels] : 0;
      let p;
      if (filter === 0) p = 0;
      else if (filter === 1) p = a;
      else if (filter === 2) p = b;
      else if (filter === 3) p = (a + b) >> 1;
      else { const q = a + b - c, pa = Math.abs(q - a), pb = Math.abs(q - b), pc = Math.abs(q - c); p = pa <= pb && pa <= pc ? a : pb <= pc ? b : c; }
      px[y * stride + x] = (line[x] + p) & 255;
    }
  }
  return { width, height, channels, pixels: px };
}
