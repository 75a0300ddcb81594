// What every browser test and benchmark shares: Debian's Chromium through playwright-core with one set of flags,
// and one static file server on 127.0.0.1. Used by tests/page/, tests/consumer/ and bench/.
import { existsSync, readFileSync, statSync } from "node:fs";
import { createServer } from "node:http";
import { extname, join, resolve, sep } from "node:path";

/** The browser: Debian's Chromium (`playwright install` cannot download here), or $CHROMIUM. */
export const CHROMIUM = process.env.CHROMIUM || "/usr/bin/chromium";

/**
 * Headless, as root, with a fresh profile (Playwright's own). Without the networking flags Chromium floods the
 * closed network with refused connections (../shared/docs/toolchain.md).
 */
export const CHROMIUM_FLAGS = [
  "--headless",
  "--no-sandbox",
  "--disable-gpu",
  "--disable-quic",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  "--no-first-run",
];

/** A playwright-core `Browser` running CHROMIUM with CHROMIUM_FLAGS and any `args` after them; `close()` it. */
export async function launchChromium(args = []) {
  const { chromium } = await import("playwright-core");
  return chromium.launch({ executablePath: CHROMIUM, headless: true, args: [...CHROMIUM_FLAGS, ...args] });
}

const TYPES = {
  ".html": "text/html; charset=utf-8",
  ".js": "text/javascript",
  ".mjs": "text/javascript",
  ".css": "text/css",
  ".json": "application/json",
  ".wasm": "application/wasm", // what WebAssembly.instantiateStreaming insists on
  ".png": "image/png",
  ".jpg": "image/jpeg",
  ".jpeg": "image/jpeg",
  ".bmp": "image/bmp",
  ".tif": "image/tiff",
  ".tiff": "image/tiff",
  ".svg": "image/svg+xml",
  ".csv": "text/csv",
  ".txt": "text/plain; charset=utf-8",
  ".md": "text/markdown; charset=utf-8",
};

/**
 * Serves the files under `root` on 127.0.0.1 at a free port, a folder by its index.html. `mounts` maps URL
 * prefixes ending in "/" to other folders (`{ "/node_modules/ga-orient/": dir }`); `pages` maps paths to fixed
 * HTML. Nothing outside those folders is served. Resolves to `{ url, close }`, `url` ending in "/".
 */
export async function serveStatic(root, { mounts = {}, pages = {} } = {}) {
  const bases = [...Object.entries(mounts), ["/", root]]
    .map(([prefix, dir]) => [prefix, resolve(dir)])
    .sort(([a], [b]) => b.length - a.length); // the longest prefix that matches wins
  const server = createServer((req, res) => {
    let path;
    try {
      path = decodeURIComponent(new URL(req.url, "http://x").pathname);
    } catch {
      return res.writeHead(400).end();
    }
    if (path in pages) return res.writeHead(200, { "content-type": TYPES[".html"] }).end(pages[path]);
    const [prefix, dir] = bases.find(([p]) => path.startsWith(p));
    let file = resolve(dir, `.${sep}${path.slice(prefix.length)}`);
    if (file !== dir && !file.startsWith(dir + sep)) return res.writeHead(403).end();
    if (existsSync(file) && statSync(file).isDirectory()) file = join(file, "index.html");
    if (!existsSync(file)) return res.writeHead(404).end();
    res.writeHead(200, { "content-type": TYPES[extname(file).toLowerCase()] ?? "application/octet-stream" });
    res.end(req.method === "HEAD" ? undefined : readFileSync(file));
  });
  await new Promise((ok, fail) => server.once("error", fail).listen(0, "127.0.0.1", ok));
  return {
    url: `http://127.0.0.1:${server.address().port}/`,
    close: () => {
      server.closeAllConnections(); // keep-alive connections would hold close() open
      return new Promise((ok) => server.close(ok));
    },
  };
}
