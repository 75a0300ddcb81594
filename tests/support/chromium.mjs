import { readFileSync } from "node:fs";

// What every browser test and benchmark shares: Debian's Chromium through playwright-core with one set of flags,
// and one static file server on 127.0.0.1. Used by tests/page/, tests/consumer/ and bench/.

// The flags and the binary are the ones in webdriver.json, which wasm-bindgen-test-runner reads for the wasm tests
// in Chromium: one set for every browser run.
const webdriver = JSON.parse(readFileSync(new URL("../../webdriver.json", import.meta.url), "utf8"))["goog:chromeOptions"];

/** The browser: Debian's Chromium (`playwright install` cannot download here), or $CHROMIUM. */
export const CHROMIUM = process.env.CHROMIUM || webdriver.binary;

/**
 * Headless, as root, with a fresh profile (Playwright's own). Without the networking flags Chromium floods the
 * closed network with refused connections (../shared/docs/toolchain.md).
 */
export const CHROMIUM_FLAGS = webdriver.args;

/** A playwright-core `Browser` running CHROMIUM with CHROMIUM_FLAGS and any `args` after them; `close()` it. */
export async function launchChromium(args = []) {
  const { chromium } = await import("playwright-core");
  return chromium.launch({ executablePath: CHROMIUM, headless: true, args: [...CHROMIUM_FLAGS, ...args] });
}

// The static file server is the demo's own (scripts/static-server.mjs): one server for the page and its tests.
export { serveStatic } from "../../scripts/static-server.mjs";
