// The README's bundler recipes, built as a user builds them: apps/ (one tiny app per bundler, importing the
// installed "ga-orient") is bundled by Vite (`vite build`, and its dev server) and by webpack 5, each with the
// samples beside it. run.mjs then loads each in headless Chromium and checks the estimate. Vite and webpack are
// devDependencies of the repository, run through their JS APIs with the options a config file would hold.
import { copyFileSync, cpSync, mkdirSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { fileURLToPath } from "node:url";

/**
 * Copies apps/ into `project/apps` with a `public/` of the case's two samples and case.json (Vite serves and
 * copies public/ as is; webpack's output gets the same files).
 */
export function prepareApps(project, samples, c) {
  const app = join(project, "apps");
  cpSync(fileURLToPath(new URL("./apps/", import.meta.url)), app, { recursive: true });
  const pub = join(app, "public");
  mkdirSync(pub, { recursive: true });
  for (const f of [c.reference, c.test]) copyFileSync(join(samples, f), join(pub, f));
  writeFileSync(join(pub, "case.json"), JSON.stringify(c));
  return app;
}

/** The Vite recipe's options: none beyond the app's folder (no vite.config, no plugin). */
const viteConfig = (app) => ({ root: app, configFile: false, logLevel: "warn" });

/** `vite build` of the app → its dist/ folder. */
export async function viteBuild(app) {
  const { build } = await import("vite");
  await build({ ...viteConfig(app), build: { outDir: "dist", emptyOutDir: true } });
  return join(app, "dist");
}

/** `vite` (the dev server) on the app, on 127.0.0.1 → `{ url, close }`. */
export async function viteDev(app) {
  const { createServer } = await import("vite");
  // Port 5173, or the next free one (resolvedUrls says which).
  const server = await createServer({ ...viteConfig(app), server: { host: "127.0.0.1" } });
  await server.listen();
  return { url: server.resolvedUrls.local[0], close: () => server.close() };
}

/** The webpack 5 recipe's webpack.config.js: entry and output only. */
export const webpackConfig = (app) => ({
  mode: "production",
  context: app,
  entry: "./webpack-main.js",
  output: { path: join(app, "webpack-dist"), clean: true },
});

/** webpack 5 (production) of the app → its output folder, with a page and the public/ files. */
export async function webpackBuild(app) {
  const { default: webpack } = await import("webpack");
  const config = webpackConfig(app);
  const stats = await new Promise((ok, fail) => webpack(config, (err, s) => (err ? fail(err) : ok(s))));
  if (stats.hasErrors()) throw new Error(`webpack: ${stats.toString("errors-only")}`);
  const out = config.output.path;
  cpSync(join(app, "public"), out, { recursive: true });
  writeFileSync(join(out, "index.html"), `<!doctype html>\n<meta charset="utf-8">\n<title>ga-orient bundled by webpack</title>\n<script src="./main.js"></script>\n`);
  return out;
}
