// One static file server on 127.0.0.1, for the demo page (scripts/demo.sh) and every browser test and benchmark
// (through tests/support/chromium.mjs). Run as a program it serves the repository:
//
//   node scripts/static-server.mjs [PORT]      (PORT 0 or taken: a free one)
import { existsSync, readFileSync, statSync } from "node:fs";
import { createServer } from "node:http";
import { dirname, extname, join, resolve, sep } from "node:path";
import { fileURLToPath } from "node:url";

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
 * HTML. Nothing outside those folders is served. `port` 0 picks a free one. Resolves to `{ url, close }`, `url`
 * ending in "/".
 */
export async function serveStatic(root, { mounts = {}, pages = {}, port = 0 } = {}) {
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
  await new Promise((ok, fail) => server.once("error", fail).listen(port, "127.0.0.1", ok));
  return {
    url: `http://127.0.0.1:${server.address().port}/`,
    close: () => {
      server.closeAllConnections(); // keep-alive connections would hold close() open
      return new Promise((ok) => server.close(ok));
    },
  };
}

if (process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const root = join(dirname(fileURLToPath(import.meta.url)), "..");
  const wanted = Number(process.argv[2] ?? 8000);
  const served = await serveStatic(root, { port: wanted }).catch(() => serveStatic(root));
  console.log(`\n== ga-orient demo page: ${served.url}  (Ctrl-C stops the server)\n`);
}
