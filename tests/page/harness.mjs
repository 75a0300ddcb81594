// Shared set-up for the page tests: a static server on 127.0.0.1 (a free port), Debian's Chromium through
// playwright-core with the flags from ../shared/docs/toolchain.md, and a few generated bad files.

import { spawn } from 'node:child_process';
import { mkdtempSync, mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { deflateSync } from 'node:zlib';
import { chromium } from 'playwright-core';

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
export const ARTIFACTS = join(ROOT, 'artifacts');

/** Starts `python3 -m http.server` on a free port (port 0; the server prints the one it got). */
export function startServer() {
  return new Promise((resolvePromise, reject) => {
    const proc = spawn('python3', ['-u', '-m', 'http.server', '--bind', '127.0.0.1', '0'], {
      cwd: ROOT,
      stdio: ['ignore', 'pipe', 'pipe'],
    });
    let out = '';
    const timer = setTimeout(() => reject(new Error(`http.server did not start: ${out}`)), 15000);
    proc.stdout.on('data', (chunk) => {
      out += chunk;
      const m = /port (\d+)/.exec(out);
      if (m) {
        clearTimeout(timer);
        resolvePromise({ url: `http://127.0.0.1:${m[1]}/`, stop: () => proc.kill('SIGTERM') });
      }
    });
    proc.stderr.on('data', () => {}); // request log
    proc.on('exit', (code) => reject(new Error(`http.server exited (${code}): ${out}`)));
  });
}

/** Headless Debian Chromium with a fresh profile and a fake camera. */
export async function launchBrowser() {
  const profile = mkdtempSync(join(tmpdir(), 'ga-orient-chromium-'));
  const browser = await chromium.launchPersistentContext(profile, {
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: [
      '--headless',
      '--no-sandbox',
      '--disable-gpu',
      '--disable-quic',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
      '--no-first-run',
      '--use-fake-device-for-media-stream',
      '--use-fake-ui-for-media-stream',
    ],
    viewport: { width: 1280, height: 800 },
    acceptDownloads: true,
  });
  return {
    context: browser,
    close: async () => {
      await browser.close();
      rmSync(profile, { recursive: true, force: true });
    },
  };
}

/** Smallest turn between two angles, in degrees. */
export function turn(a, b) {
  const d = Math.abs((((a - b) % 360) + 360) % 360);
  return Math.min(d, 360 - d);
}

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
