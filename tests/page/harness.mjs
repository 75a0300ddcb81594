// Shared set-up for the page tests: the repository served on 127.0.0.1 and Debian's Chromium, both from
// tests/support/chromium.mjs (as every browser test and benchmark), and a few generated bad files.

import { mkdtempSync, mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { deflateSync } from 'node:zlib';
import { launchChromium, serveStatic } from '../support/chromium.mjs';

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
export const ARTIFACTS = join(ROOT, 'artifacts');
/** The shared data beside the checkout (CC BY 4.0 frames); tests that read it skip when it is absent. */
export const SHARED = resolve(ROOT, '../shared/data');

/** Serves the repository (the page is its index.html) on 127.0.0.1 at a free port → `{ url, stop }`. */
export async function startServer() {
  const server = await serveStatic(ROOT);
  return { url: server.url, stop: server.close };
}

/**
 * A Y4M video (Chromium's fake camera plays it in a loop) of one bundled real camera frame, decoded by the wasm
 * package itself: the live-camera test then sees a real workbench frame, not a test pattern.
 */
export async function realCameraVideo(sample) {
  const { decodeImage } = await import(join(ROOT, 'pkg/node.js'));
  const img = decodeImage(readFileSync(join(ROOT, 'samples', sample)));
  // 4:2:0 needs even sides.
  const w = img.width & ~1;
  const h = img.height & ~1;
  const px = (x, y) => {
    const i = (y * img.width + x) * 4;
    return [img.data[i], img.data[i + 1], img.data[i + 2]];
  };
  const Y = Buffer.alloc(w * h);
  const U = Buffer.alloc((w / 2) * (h / 2));
  const V = Buffer.alloc((w / 2) * (h / 2));
  const clamp = (v) => Math.max(0, Math.min(255, Math.round(v)));
  for (let y = 0; y < h; y++) {
    for (let x = 0; x < w; x++) {
      const [r, g, b] = px(x, y);
      Y[y * w + x] = clamp(0.299 * r + 0.587 * g + 0.114 * b);
    }
  }
  for (let y = 0; y < h / 2; y++) {
    for (let x = 0; x < w / 2; x++) {
      let [r, g, b] = [0, 0, 0];
      for (const [dx, dy] of [[0, 0], [1, 0], [0, 1], [1, 1]]) {
        const p = px(2 * x + dx, 2 * y + dy);
        r += p[0] / 4; g += p[1] / 4; b += p[2] / 4;
      }
      U[y * (w / 2) + x] = clamp(-0.168736 * r - 0.331264 * g + 0.5 * b + 128);
      V[y * (w / 2) + x] = clamp(0.5 * r - 0.418688 * g - 0.081312 * b + 128);
    }
  }
  const path = join(ensureArtifacts(), `camera-${sample.replace(/\.[^.]*$/, '')}.y4m`);
  const frame = Buffer.concat([Buffer.from('FRAME\n'), Y, U, V]);
  writeFileSync(path, Buffer.concat([Buffer.from(`YUV4MPEG2 W${w} H${h} F10:1 Ip A1:1 C420jpeg\n`), frame, frame]));
  return path;
}

/**
 * Headless Chromium (tests/support) with a fake camera: a test pattern, or `video`, a Y4M file.
 * → `{ context, traceMainThread, close }`
 */
export async function launchBrowser(video = null) {
  const browser = await launchChromium([
    '--use-fake-device-for-media-stream',
    '--use-fake-ui-for-media-stream',
    ...(video ? [`--use-file-for-fake-video-capture=${video}`] : []),
  ]);
  const context = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true, permissions: ['camera'] });
  return { context, traceMainThread: (page) => traceMainThread(browser, page), close: () => browser.close() };
}

/**
 * Starts a Chromium trace; the returned `stop()` resolves to the longest stretch of work (a task, or a microtask
 * checkpoint outside one) that `page`'s main thread ran since, `{ events, wallMs, cpuMs }`. `cpuMs` is the thread's
 * own CPU time in it: what the page made the thread do, which a VM's scheduler lengthens in wall time but not in
 * CPU time. The page marks its thread in the trace (console.timeStamp): other pages' renderers are left out.
 */
async function traceMainThread(browser, page) {
  const MARK = 'ga-orient: the watched main thread';
  await browser.startTracing(undefined, { categories: ['toplevel', 'devtools.timeline'] });
  await page.evaluate((mark) => console.timeStamp(mark), MARK);
  return async () => {
    const { traceEvents } = JSON.parse(String(await browser.stopTracing()));
    const mark = traceEvents.find((e) => e.name === 'TimeStamp' && e.args?.data?.message === MARK);
    if (!mark) throw new Error("the trace holds no mark of the page's main thread");
    // Every complete event of the thread: a task, or a microtask checkpoint run outside one (a promise's
    // callbacks after a decode). An event nested in another lasts less, so the longest is a top-level one.
    const events = traceEvents.filter((e) => e.ph === 'X' && e.pid === mark.pid && e.tid === mark.tid);
    if (!events.length) throw new Error("the trace holds no task of the page's main thread");
    const most = (f) => Math.max(...events.map(f)) / 1000; // µs → ms
    return { events: events.length, wallMs: most((e) => e.dur), cpuMs: most((e) => e.tdur ?? e.dur) };
  };
}

/**
 * Starts watching how freely the page's main thread runs; the returned `stop()` resolves to the figures since:
 * - `tick`: the longest gap between the ticks of a setTimeout(0) chain. Chromium clamps nested timeouts to 4 ms,
 *   so ticks come every ~4 ms on a free thread (cheap: no busy loop to compete with the worker for the CPU) and a
 *   task that holds the thread for B ms makes a gap of B to B + 4 ms;
 * - `frame`: the longest gap between animation frames (16.7 ms apart; a frame skipped makes a gap of ≥ 33 ms);
 * - `longTasks`: the durations of the long tasks (≥ 50 ms by definition) a PerformanceObserver({ type: 'longtask',
 *   buffered: true }) saw start in that time.
 */
export async function watchMainThread(page) {
  await page.evaluate(() => {
    const w = { t0: performance.now(), on: true, tick: 0, frame: 0, ticks: 0, frames: 0, long: [] };
    w.lastTick = w.t0;
    const tick = () => {
      const t = performance.now();
      w.tick = Math.max(w.tick, t - w.lastTick);
      w.lastTick = t;
      w.ticks++;
      if (w.on) setTimeout(tick, 0);
    };
    let lastFrame = null;
    const frame = () => {
      const t = performance.now();
      if (lastFrame !== null) w.frame = Math.max(w.frame, t - lastFrame);
      lastFrame = t;
      w.frames++;
      if (w.on) requestAnimationFrame(frame);
    };
    setTimeout(tick, 0);
    requestAnimationFrame(frame);
    w.seen = (entries) => { for (const e of entries) if (e.startTime >= w.t0) w.long.push(e.duration); };
    w.observer = new PerformanceObserver((list) => w.seen(list.getEntries()));
    w.observer.observe({ type: 'longtask', buffered: true });
    window.__mainThread = w;
  });
  return () => page.evaluate(() => {
    const w = window.__mainThread;
    const now = performance.now();
    w.on = false;
    w.seen(w.observer.takeRecords());
    w.observer.disconnect();
    return { ms: now - w.t0, tick: Math.max(w.tick, now - w.lastTick), frame: w.frame, ticks: w.ticks, frames: w.frames, longTasks: w.long };
  });
}

/** Smallest turn between two angles, in degrees. */
export { angleDiff as turn } from '../support/angles.mjs';

// --- generated bad inputs -------------------------------------------------------------------------------------

const CRC_TABLE = Array.from({ length: 256 }, (_, n) => {
  let c = n;
  for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
  return c >>> 0;
});
function crc32(buf) {
  let c = 0xffffffff;
  for (const b of buf) c = CRC_TABLE[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}
function chunk(type, data) {
  const len = Buffer.alloc(4);
  len.writeUInt32BE(data.length);
  const body = Buffer.concat([Buffer.from(type, 'ascii'), data]);
  const crc = Buffer.alloc(4);
  crc.writeUInt32BE(crc32(body));
  return Buffer.concat([len, body, crc]);
}
/** An 8-bit grayscale PNG; `rows` false writes a header only (for the "huge" case). */
export function grayPng(width, height, value, rows = true) {
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0);
  ihdr.writeUInt32BE(height, 4);
  ihdr[8] = 8; // bit depth
  ihdr[9] = 0; // grayscale
  const raw = rows ? Buffer.alloc((width + 1) * height, value) : Buffer.alloc(0);
  if (rows) for (let y = 0; y < height; y++) raw[y * (width + 1)] = 0; // filter byte
  return Buffer.concat([
    Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]),
    chunk('IHDR', ihdr),
    chunk('IDAT', deflateSync(raw)),
    chunk('IEND', Buffer.alloc(0)),
  ]);
}

/** Writes the bad files into a temporary folder and returns their paths. */
export function makeBadFiles() {
  const dir = mkdtempSync(join(tmpdir(), 'ga-orient-bad-'));
  const good = readFileSync(join(ROOT, 'samples/sil_bat.png'));
  const files = {
    text: join(dir, 'notes.png'),
    corrupt: join(dir, 'truncated.png'),
    blank: join(dir, 'blank.png'),
    huge: join(dir, 'huge.png'),
  };
  writeFileSync(files.text, 'this is not an image\n');
  writeFileSync(files.corrupt, good.subarray(0, Math.floor(good.length / 3)));
  writeFileSync(files.blank, grayPng(120, 120, 200));
  writeFileSync(files.huge, grayPng(60000, 60000, 0, false));
  return { files, cleanup: () => rmSync(dir, { recursive: true, force: true }) };
}

export function ensureArtifacts() {
  mkdirSync(ARTIFACTS, { recursive: true });
  return ARTIFACTS;
}
