// The demo page, driven in real headless Chromium against the real wasm package (pkg/, built by
// scripts/build-wasm.sh). Run: node --test tests/page/page.test.mjs  (scripts/test.sh does).

import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { existsSync, readFileSync } from 'node:fs';
import { basename, join } from 'node:path';
import { ARTIFACTS, ROOT, SHARED, ensureArtifacts, launchBrowser, makeBadFiles, realCameraVideo, startServer, turn, watchMainThread } from './harness.mjs';

const RUN_TIMEOUT = 120_000;

let server;
let browser;
let bad;
const pageErrors = [];

// Bundled pairs only, so that the page tests run on a clone with nothing beside it: two studio pairs (the test is
// the reference turned digitally) and a real camera pair (samples/README.md; truth from ../shared/data/real).
const SAMPLES = join(ROOT, 'samples');
const caseA = { reference: 'ocv_stuff_pencil.png', test: 'ocv_stuff_pencil_rot50.png', truth: 50 };
const caseB = { reference: 'sil_bat.png', test: 'sil_bat_rot150.png', truth: 150 };
const RATCHET = { reference: 'real_20231102150041.jpg', test: 'real_20231102150047.jpg', truth: 185.34 };
const ref = (c) => join(SAMPLES, c.reference);
const tst = (c) => join(SAMPLES, c.test);

// The library as Node loads it (in before()), to compare what the page shows with what the library says.
let lib;

/** Opens the page; `seed` (default '1') is typed into the Seed field, so that runs are reproducible (null: left
 * empty, each run draws one). */
async function openPage(viewport = { width: 1280, height: 800 }, { seed = '1' } = {}) {
  const page = await browser.context.newPage();
  await page.setViewportSize(viewport);
  page.on('pageerror', (err) => pageErrors.push(String(err)));
  await page.goto(server.url);
  await page.waitForFunction(() => document.body.dataset.wasm === 'ready', null, { timeout: 60_000 });
  // The page loads a sample pair by itself: wait for it so it cannot race with the uploads below.
  await page.waitForFunction(() => document.body.dataset.test, null, { timeout: 30_000 });
  if (seed != null) await page.fill('#seed', seed);
  return page;
}

async function upload(page, role, path) {
  await page.setInputFiles(`#${role}-input`, path);
  const name = basename(path);
  await page.waitForFunction(([r, n]) => document.body.dataset[r] === n || document.querySelector('#error').textContent, [role, name]);
  assert.equal(await page.textContent('#error'), '', `uploading ${name} as ${role}`);
}

async function run(page, mode) {
  await page.selectOption('#mode', mode);
  await page.selectOption('#speed', '0');
  await page.click('#run');
  await page.waitForFunction(() => ['done', 'error'].includes(document.body.dataset.state) && document.querySelector('#run'), null, { timeout: RUN_TIMEOUT });
  assert.equal(await page.textContent('#error'), '', `${mode} run reported an error`);
  assert.equal(await page.evaluate(() => document.body.dataset.state), 'done');
  return Number(await page.textContent('#result-angle'));
}

before(async () => {
  assert.ok(existsSync(join(ROOT, 'pkg/ga_orient.js')), 'pkg/ is missing: run bash scripts/build-wasm.sh first');
  lib = await import(join(ROOT, 'pkg/node.js'));
  ensureArtifacts();
  server = await startServer();
  // The fake camera shows the ratchet's test frame (a real workbench frame, turned 185.34° from the reference).
  browser = await launchBrowser(await realCameraVideo(RATCHET.test));
  bad = makeBadFiles();
});

after(async () => {
  await browser?.close();
  server?.stop();
  bad?.cleanup();
});

describe('demo page', () => {
  test('robust mode: a plain tool case is estimated within 1° of the truth', { timeout: RUN_TIMEOUT }, async () => {
    const page = await openPage();
    await upload(page, 'reference', ref(caseA));
    await upload(page, 'test', tst(caseA));
    // The thresholding view is filled: both edge maps have white pixels on black.
    for (const id of ['#reference-edges', '#test-edges']) {
      const white = await page.$eval(id, (c) => {
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] > 128) n++;
        return n;
      });
      assert.ok(white > 10, `${id} shows an edge map (${white} white pixels)`);
    }
    const angle = await run(page, 'robust');
    const truth = caseA.truth;
    assert.ok(turn(angle, truth) <= 1, `estimated ${angle}°, true ${truth}°`);
    assert.ok(Number(await page.textContent('#generation')) >= 1, 'the generation counter moved');
    const chartInk = await page.$eval('#fitness-chart', (c) => {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 3; i < d.length; i += 4) if (d[i]) n++;
      return n;
    });
    assert.ok(chartInk > 1000, 'the fitness chart was drawn');
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: join(ARTIFACTS, 'page-desktop.png') });
    await page.locator('#ga').scrollIntoViewIfNeeded();
    await page.evaluate(() => document.querySelector('#ga').scrollIntoView());
    await page.screenshot({ path: join(ARTIFACTS, 'page-desktop-ga.png') });
    await page.screenshot({ path: join(ARTIFACTS, 'page-desktop-full.png'), fullPage: true });
    await page.close();
  });

  test('paper mode finishes and reports an angle', { timeout: RUN_TIMEOUT }, async () => {
    const page = await openPage({ width: 390, height: 844 });
    await upload(page, 'reference', ref(caseA));
    await upload(page, 'test', tst(caseA));
    const angle = await run(page, 'paper');
    assert.ok(Number.isFinite(angle) && angle >= 0 && angle < 360, `paper mode reported ${angle}`);
    assert.equal(await page.textContent('#result-generations'), '100');
    const width = await page.evaluate(() => document.documentElement.scrollWidth);
    assert.ok(width <= 390, `no horizontal scrolling at phone width (document is ${width} px wide)`);
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: join(ARTIFACTS, 'page-phone.png') });
    await page.evaluate(() => document.querySelector('#result-title').scrollIntoView());
    await page.screenshot({ path: join(ARTIFACTS, 'page-phone-result.png') });
    await page.screenshot({ path: join(ARTIFACTS, 'page-phone-full.png'), fullPage: true });
    await page.close();
  });

  test('bad files show #error and a following good run still works', { timeout: RUN_TIMEOUT }, async () => {
    const page = await openPage();
    await upload(page, 'reference', ref(caseB));
    for (const [kind, path] of Object.entries(bad.files)) {
      await page.evaluate(() => { document.querySelector('#error').textContent = ''; });
      await page.setInputFiles('#test-input', path);
      await page.waitForFunction(() => document.querySelector('#error').textContent !== '', null, { timeout: 30_000 });
      const message = await page.textContent('#error');
      assert.equal(await page.evaluate(() => document.body.dataset.state), 'error', kind);
      assert.ok(message.length > 10, `${kind}: ${message}`);
      if (kind === 'huge') assert.match(message, /large|megapixel|limit/i);
      if (kind === 'blank') assert.match(message, /object/i);
      if (kind === 'text') await page.screenshot({ path: join(ARTIFACTS, 'page-error.png') });
    }
    await upload(page, 'test', tst(caseB));
    const angle = await run(page, 'robust');
    assert.ok(turn(angle, caseB.truth) <= 1, `after errors: ${angle}° vs ${caseB.truth}°`);
    await page.close();
  });

  test('the Worker keeps the main thread responsive during Evaluate (Fig. 3 table)', { timeout: 300_000 }, async () => {
    const page = await openPage();
    // Heavier than the default so that a run on the main thread would freeze it for seconds, on a quiet machine
    // too: the paper's GA at 400 px for 200 generations (each generation is two IoU evaluations over the frame;
    // robust mode stops early and is too quick to tell).
    await upload(page, 'reference', join(ROOT, 'samples/sil_key_a_400.png'));
    await page.selectOption('#mode', 'paper');
    await page.fill('#working-size', '400');
    await page.fill('#generations', '200');
    await page.evaluate(() => {
      window.__ticks = [];
      window.__timer = setInterval(() => window.__ticks.push(performance.now()), 50);
    });
    await page.click('#evaluate');
    await page.waitForFunction(() => document.body.dataset.state === 'running');
    await page.waitForFunction(() => ['done', 'error'].includes(document.body.dataset.state), null, { timeout: 280_000 });
    assert.equal(await page.textContent('#error'), '');
    const { ticks, gap, span } = await page.evaluate(() => {
      clearInterval(window.__timer);
      const t = window.__ticks;
      let gap = 0;
      for (let i = 1; i < t.length; i++) gap = Math.max(gap, t[i] - t[i - 1]);
      return { ticks: t.length, gap, span: t[t.length - 1] - t[0] };
    });
    const compute = await page.$$eval('#eval-table tbody tr', (trs) => trs.reduce((s, tr) => s + parseFloat(tr.children[6].textContent), 0));
    console.log(`# evaluate: ${compute.toFixed(0)} ms of estimates; timer fired ${ticks} times over ${span.toFixed(0)} ms, longest gap ${gap.toFixed(0)} ms`);
    assert.ok(compute > 800, `the evaluation took long enough to tell (${compute.toFixed(0)} ms)`);
    // A 50 ms timer on a free main thread: most ticks arrive, and no gap comes near one estimate's length.
    assert.ok(ticks >= (span / 50) * 0.3, `timer fired ${ticks} times over ${span.toFixed(0)} ms`);
    assert.ok(gap < Math.min(1000, compute / 4), `longest gap between timer ticks ${gap.toFixed(0)} ms`);
    const rows = await page.$$eval('#eval-table tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
    assert.equal(rows.length, 6);
    assert.deepEqual(rows.map((r) => Number(r[1])), [320, 150, 330, 190, 320, 50]);
    for (const r of rows) assert.ok(Number.isFinite(Number(r[2])), `estimated cell ${r[2]}`);
    assert.match(await page.textContent('#eval-summary'), /°/);
    const download = page.waitForEvent('download');
    await page.click('#download-csv');
    const csv = await (await download).createReadStream();
    let text = '';
    for await (const chunk of csv) text += chunk;
    assert.equal(text.trim().split('\n').length, 7, 'CSV has a header and six rows');
    await page.screenshot({ path: join(ARTIFACTS, 'page-evaluate.png'), fullPage: true });
    await page.close();
  });

  test('make a test image: the known truth is shown next to the estimate', { timeout: RUN_TIMEOUT }, async () => {
    const page = await openPage();
    // Keyboard only: type the angle, Enter on "Make test", Space on "Run".
    await page.focus('#make-angle');
    await page.keyboard.press('Control+A');
    await page.keyboard.type('123');
    await page.focus('#make-test');
    await page.keyboard.press('Enter');
    await page.waitForFunction(() => /made here/.test(document.body.dataset.test ?? ''));
    await page.selectOption('#speed', '60');
    await page.focus('#run');
    await page.keyboard.press('Space');
    await page.waitForFunction(() => document.body.dataset.state === 'running');
    await page.evaluate(() => document.querySelector('#ga').scrollIntoView());
    await page.screenshot({ path: join(ARTIFACTS, 'page-running-focus.png') });
    await page.waitForFunction(() => ['done', 'error'].includes(document.body.dataset.state), null, { timeout: RUN_TIMEOUT });
    assert.equal(await page.textContent('#error'), '');
    const angle = Number(await page.textContent('#result-angle'));
    assert.ok(turn(angle, 123) <= 1, `made test 123°, estimated ${angle}°`);
    assert.match(await page.textContent('#result-truth'), /123/);
    const download = page.waitForEvent('download');
    await page.click('#download-json');
    let text = '';
    for await (const chunk of await (await download).createReadStream()) text += chunk;
    const json = JSON.parse(text);
    assert.equal(json.trueAngleDeg, 123);
    assert.ok(json.generations.length >= 1 && json.estimate.angleDeg === angle || turn(json.estimate.angleDeg, angle) < 0.01);
    await page.close();
  });

  test('drag and drop, then Step / Pause / Reset drive the GA one generation at a time', { timeout: RUN_TIMEOUT }, async () => {
    const page = await openPage();
    for (const [role, path] of [['reference', ref(caseB)], ['test', tst(caseB)]]) {
      const bytes = [...readFileSync(path)];
      const name = basename(path);
      const dt = await page.evaluateHandle(([b, n]) => {
        const d = new DataTransfer();
        d.items.add(new File([new Uint8Array(b)], n, { type: 'image/png' }));
        return d;
      }, [bytes, name]);
      await page.dispatchEvent(`#${role}-drop`, 'drop', { dataTransfer: dt });
      await page.waitForFunction(([r, n]) => document.body.dataset[r] === n, [role, name]);
    }
    await page.selectOption('#mode', 'paper');
    await page.click('#step');
    await page.waitForFunction(() => document.querySelector('#generation').textContent === '1');
    await page.click('#step');
    await page.waitForFunction(() => document.querySelector('#generation').textContent === '2');
    assert.equal(await page.evaluate(() => document.body.dataset.state), 'running');
    await page.click('#pause'); // resume
    await page.waitForFunction(() => Number(document.querySelector('#generation').textContent) > 2);
    await page.click('#pause'); // pause again
    await page.click('#reset');
    await page.waitForFunction(() => document.querySelector('#generation').textContent === '0');
    assert.equal(await page.evaluate(() => document.body.dataset.state), 'idle');
    assert.equal(await page.textContent('#result-angle'), '');
    await page.close();
  });

  test('live camera: real workbench frames are estimated live against the reference', { timeout: RUN_TIMEOUT }, async () => {
    const page = await openPage();
    await page.click(`.sample[aria-label^="Sample ratchet, camera"]`);
    await page.waitForFunction((n) => document.body.dataset.test === n, RATCHET.test);
    await page.click('#camera');
    await page.waitForFunction(() => document.body.dataset.camera === 'on', null, { timeout: 30_000 });
    const live = async (n) => {
      const before = await page.evaluate(() => Number(document.body.dataset.liveCount ?? 0));
      await page.waitForFunction((k) => Number(document.body.dataset.liveCount ?? 0) >= k, before + n, { timeout: 60_000 });
      return Number(await page.textContent('#live-angle'));
    };
    // The camera shows the ratchet turned by hand: the live estimate agrees with the truth of the pair.
    const angle = await live(3);
    assert.match(await page.textContent('#live-status'), new RegExp(`against ${RATCHET.reference}`));
    assert.ok(turn(angle, RATCHET.truth) <= 5, `live ${angle}° vs ${RATCHET.truth}°`);
    assert.ok(Number(await page.textContent('#live-confidence')) > 0.5);
    // Frames follow each other as fast as the worker answers, against a reference prepared once: the rate over the
    // last 3 s of 640 × 480 frames (printed; issue 15's target is 30 frames/s in headless Chromium).
    await page.waitForTimeout(3_000);
    const rate = Number(await page.evaluate(() => document.body.dataset.liveRate));
    console.log(`# live camera: ${rate} frames/s (640 × 480 real workbench frames, prepared reference)`);
    assert.ok(rate >= 5, `live rate ${rate}/s`);
    await page.screenshot({ path: join(ARTIFACTS, 'page-camera.png') });
    // Its own frame as the reference: the live angle is then about 0°.
    await page.click('#camera-reference');
    await page.waitForFunction(() => document.body.dataset.reference === 'camera frame' || document.querySelector('#error').textContent);
    assert.equal(await page.textContent('#error'), '');
    assert.ok(turn(await live(3), 0) <= 1, 'a frame against itself');
    await page.click('#camera');
    await page.waitForFunction(() => document.body.dataset.camera === 'off');
    await page.close();
  });

  test('a real camera pair: the tool is found and boxed, the thresholding view shows the flattened light, an ROI dragged on the reference is used', { timeout: RUN_TIMEOUT }, async () => {
    const page = await openPage();
    await page.click(`.sample[aria-label^="Sample ratchet, camera"]`);
    await page.waitForFunction((n) => document.body.dataset.test === n, RATCHET.test);
    assert.equal(await page.evaluate(() => document.body.dataset.referenceFlattened), 'true');
    assert.equal(await page.evaluate(() => document.body.dataset.testFlattened), 'true');
    assert.equal(await page.isVisible('#reference-deviations'), true, 'the flattened deviations are shown');
    // The found box is the tool's (../shared/data/real/object_boxes.csv: 384, 235, 125 × 142), drawn on the image.
    const box = (await page.evaluate(() => document.body.dataset.referenceBox)).split(',').map(Number);
    for (const [got, want] of box.map((v, i) => [v, [384, 235, 125, 142][i]])) assert.ok(Math.abs(got - want) < 15, `box ${box}`);
    const teal = await page.$eval('#reference-original', (c, [x, y]) => {
      const d = c.getContext('2d').getImageData(x - 3, y, 7, 1).data;
      for (let i = 0; i < d.length; i += 4) if (d[i + 1] > 150 && d[i + 2] > 130 && d[i] < 80) return true;
      return false;
    }, [box[0], box[1] + Math.round(box[3] / 2)]);
    assert.ok(teal, 'the found box is drawn on the reference');
    let angle = await run(page, 'robust');
    assert.ok(turn(angle, RATCHET.truth) <= 5, `real pair: ${angle}° vs ${RATCHET.truth}°`);
    const testBox = (await page.evaluate(() => document.body.dataset.testBox)).split(',').map(Number);
    for (const [got, want] of testBox.map((v, i) => [v, [359, 160, 136, 128][i]])) assert.ok(Math.abs(got - want) < 15, `test box ${testBox}`);
    await page.evaluate(() => window.scrollTo(0, 0));
    await page.screenshot({ path: join(ARTIFACTS, 'page-real-frame.png'), fullPage: true });
    // Drag a region of interest about the tool on the reference: it is shown, used, and the run still agrees.
    // Image pixel → page point on the canvas (drawn with object-fit: contain), measured now: the page may scroll.
    const onCanvas = async () => {
      await page.locator('#reference-original').scrollIntoViewIfNeeded();
      const r = await (await page.$('#reference-original')).boundingBox();
      const [cw, ch] = await page.$eval('#reference-original', (c) => [c.width, c.height]);
      const scale = Math.min(r.width / cw, r.height / ch);
      return (x, y) => [r.x + (r.width - cw * scale) / 2 + x * scale, r.y + (r.height - ch * scale) / 2 + y * scale];
    };
    let at = await onCanvas();
    await page.mouse.move(...at(330, 190));
    await page.mouse.down();
    await page.mouse.move(...at(450, 300), { steps: 5 });
    await page.mouse.move(...at(560, 420), { steps: 5 });
    await page.mouse.up();
    await page.waitForFunction(() => document.body.dataset.referenceRoi);
    const roi = (await page.evaluate(() => document.body.dataset.referenceRoi)).split(',').map(Number);
    assert.ok(Math.abs(roi[0] - 330) <= 3 && Math.abs(roi[1] - 190) <= 3 && Math.abs(roi[2] - 230) <= 4 && Math.abs(roi[3] - 230) <= 4, `roi ${roi}`);
    assert.equal(await page.isVisible('#clear-roi'), true);
    assert.match(await page.textContent('#reference-roi'), /Region of interest: x \d+, y \d+, \d+ × \d+ px/);
    angle = await run(page, 'robust');
    assert.ok(turn(angle, RATCHET.truth) <= 5, `with the ROI: ${angle}° vs ${RATCHET.truth}°`);
    // A region with no tool in it (the strip at the top) is refused with a message; the previous one stays.
    at = await onCanvas();
    await page.mouse.move(...at(5, 5));
    await page.mouse.down();
    await page.mouse.move(...at(120, 60), { steps: 5 });
    await page.mouse.up();
    await page.waitForFunction(() => document.querySelector('#error').textContent !== '');
    assert.match(await page.textContent('#error'), /region/i);
    assert.equal(await page.evaluate(() => document.body.dataset.referenceRoi), roi.join(','));
    await page.click('#clear-roi');
    await page.waitForFunction(() => document.body.dataset.referenceRoi === '');
    await page.close();
  });

  test('the option fields show the library\'s defaults; each run shows its seed, which replays it', { timeout: RUN_TIMEOUT }, async () => {
    const d = lib.defaults();
    // The page holds no copy of them.
    const app = readFileSync(join(ROOT, 'www/app.js'), 'utf8');
    assert.doesNotMatch(app, /40_000_000|auto \(\d+\)|\? 100 : 60|=== 'exhaustive'\) return/, 'app.js repeats a default of the library');
    assert.doesNotMatch(app, /% 360\) \+ 360\) % 360/, 'app.js re-implements the angle error');
    const page = await openPage(undefined, { seed: null });
    assert.equal(await page.inputValue('#mode'), d.mode);
    assert.equal(await page.inputValue('#seed'), '', 'no seed: each run draws one');
    assert.equal(await page.getAttribute('#seed', 'placeholder'), 'random');
    assert.equal(await page.getAttribute('#working-size', 'placeholder'), `${d.workingSize} px`);
    for (const mode of ['robust', 'paper', 'exhaustive', 'moments', d.mode]) {
      await page.selectOption('#mode', mode);
      const auto = (v) => (v == null ? 'auto' : `auto (${v})`);
      assert.equal(await page.getAttribute('#population', 'placeholder'), auto(d.populationSize[mode]), mode);
      assert.equal(await page.getAttribute('#generations', 'placeholder'), auto(d.generations[mode]), mode);
    }
    await upload(page, 'reference', ref(caseB));
    await upload(page, 'test', tst(caseB));
    const shown = async () => ({
      angle: await page.textContent('#result-angle'),
      seed: await page.textContent('#result-seed'),
      truth: await page.textContent('#result-truth'),
    });
    // A drawn seed is shown, and the results render as before.
    const first = await run(page, 'robust');
    const a = await shown();
    assert.match(a.seed, /^\d+$/, `seed shown: ${a.seed}`);
    assert.equal(await page.evaluate(() => document.body.dataset.seed), a.seed);
    assert.ok(Number(a.seed) <= 4294967295);
    assert.ok(turn(first, caseB.truth) <= 1, `drawn seed ${a.seed}: ${first}° vs ${caseB.truth}°`);
    // The error shown is the library's angle error.
    const err = Number(/error ([\d.]+)°/.exec(a.truth)?.[1]);
    assert.ok(Math.abs(err - lib.angleError(caseB.truth, first)) < 0.006, `${a.truth} vs ${lib.angleError(caseB.truth, first)}`);
    // The overlay at the final angle: edges (white test, orange reference, cyan where they meet) on black.
    const edges = await page.$eval('#overlay', (c) => {
      const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < px.length; i += 4) if (px[i] + px[i + 1] + px[i + 2] > 200) n++;
      return n;
    });
    assert.ok(edges > 50, `overlay drawn: ${edges} edge pixels`);
    assert.notEqual(await page.textContent('#result-generations'), '—');
    // "Reuse seed" puts it in the field; the run it gives is the same run.
    await page.click('#reuse-seed');
    assert.equal(await page.inputValue('#seed'), a.seed);
    await run(page, 'robust');
    const b = await shown();
    assert.deepEqual(b, a, 'the same seed replays the run');
    // A given seed is shown as given, and is in the downloaded run.
    await page.fill('#seed', '7');
    await run(page, 'paper');
    assert.equal(await page.textContent('#result-seed'), '7');
    assert.equal(await page.textContent('#generation-limit'), ` of at most ${d.generations.paper}`);
    const download = page.waitForEvent('download');
    await page.click('#download-json');
    let text = '';
    for await (const chunk of await (await download).createReadStream()) text += chunk;
    const json = JSON.parse(text);
    assert.equal(json.estimate.seed, 7);
    assert.equal(json.generations.length, d.generations.paper);
    assert.equal(json.generations[0].angles.length, d.populationSize.paper);
    // Step shows the seed as soon as the run starts.
    await page.fill('#seed', '');
    await page.click('#step');
    await page.waitForFunction(() => document.querySelector('#generation').textContent === '1');
    assert.match(await page.textContent('#result-seed'), /^\d+$/);
    await page.close();
  });

  test('scene view: the sample scene\'s copy of the reference is found, outlined and labelled', { timeout: RUN_TIMEOUT }, async () => {
    // Seed 0, as tests/find.rs: the copy's score is then well above the default minScore.
    const page = await openPage(undefined, { seed: '0' });
    await page.click('#scene-sample');
    await page.waitForFunction(() => ['done', 'error'].includes(document.body.dataset.sceneState), null, { timeout: RUN_TIMEOUT });
    assert.equal(await page.textContent('#error'), '');
    assert.equal(await page.evaluate(() => document.body.dataset.reference), 'scene_ref_20231102150215.jpg', 'the sample\'s reference is the page\'s');
    assert.equal(await page.getAttribute('#scene-sample', 'aria-pressed'), 'true');
    // Exactly one copy (the two other spanners are other models), at the truth of ../shared/data/scenes/scenes.csv.
    const { count, angles, corners } = await page.evaluate(() => {
      const d = document.body.dataset;
      return { count: Number(d.sceneCount), angles: d.sceneAngles.split(',').map(Number), corners: d.sceneCorners };
    });
    assert.equal(count, 1, `copies found: ${angles}`);
    assert.ok(turn(angles[0], 315.96) <= 2, `the copy is turned ${angles[0]}° (truth 315.96°)`);
    assert.equal(await page.textContent('#scene-count'), '1 copy');
    const items = await page.$$eval('#scene-list li', (lis) => lis.map((li) => li.textContent));
    assert.equal(items.length, 1);
    assert.match(items[0], new RegExp(`^${angles[0].toFixed(2)}° CCW · score 0\\.\\d{3} · at x \\d+, y \\d+$`));
    // The outline is drawn: the middle of each side of the oriented box is in the outline's colour on the canvas.
    const box = corners.split(' ').map((c) => c.split(',').map(Number));
    assert.equal(box.length, 4);
    const sides = await page.$eval('#scene-canvas', (c, box) => {
      const g = c.getContext('2d');
      return box.map(([x0, y0], i) => {
        const [x1, y1] = box[(i + 1) % 4];
        const d = g.getImageData(Math.round((x0 + x1) / 2) - 2, Math.round((y0 + y1) / 2) - 2, 5, 5).data;
        for (let k = 0; k < d.length; k += 4) if (Math.abs(d[k] - 20) < 40 && Math.abs(d[k + 1] - 184) < 40 && Math.abs(d[k + 2] - 166) < 40) return true;
        return false;
      });
    }, box);
    assert.deepEqual(sides, [true, true, true, true], `outline drawn along the box ${corners}`);
    await page.locator('#scene-drop').scrollIntoViewIfNeeded();
    await page.evaluate(() => document.querySelector('#scene-title').scrollIntoView());
    await page.screenshot({ path: join(ARTIFACTS, 'page-scene.png') });
    await page.close();
  });

  test('scene view: a find on a 40-tool frame leaves the main thread free (figures printed)', { timeout: RUN_TIMEOUT }, async (t) => {
    const scenes = join(SHARED, 'scenes');
    const frame = join(scenes, 'scenes/20231102151012.jpg');
    if (!existsSync(frame)) return t.skip(`${frame} is absent (../shared/data beside the checkout)`);
    const page = await openPage();
    await upload(page, 'reference', join(scenes, 'refs/20231102150218.jpg'));
    // Three drops of the frame, each decoded (createImageBitmap) and searched in the worker while the main thread
    // is watched from the drop to the outlines drawn.
    const runs = [];
    for (let i = 0; i < 3; i++) {
      // When the outlines are drawn (the page then says `done`), from the drop.
      await page.evaluate(() => {
        document.body.dataset.sceneState = '';
        const t0 = performance.now();
        const seen = new MutationObserver(() => {
          if (!['done', 'error'].includes(document.body.dataset.sceneState)) return;
          window.__sceneMs = performance.now() - t0;
          seen.disconnect();
        });
        seen.observe(document.body, { attributes: true, attributeFilter: ['data-scene-state'] });
      });
      const stopTrace = await browser.traceMainThread(page);
      const stop = await watchMainThread(page);
      await page.setInputFiles('#scene-input', frame);
      // Polled by a timer: Playwright's default polling runs in every animation frame, on the thread watched.
      await page.waitForFunction(() => ['done', 'error'].includes(document.body.dataset.sceneState), null, { polling: 100, timeout: 60_000 });
      const watched = await stop();
      const task = await stopTrace();
      assert.equal(await page.textContent('#error'), '');
      const { sceneMs, sceneCount, wallMs } = await page.evaluate(() => ({ ...document.body.dataset, wallMs: window.__sceneMs }));
      runs.push({ ...watched, task, findMs: Number(sceneMs), wallMs, copies: Number(sceneCount) });
    }
    for (const r of runs) {
      console.log(`# scene find, 853 × 480 frame with 40 tools (${r.copies} ${r.copies === 1 ? 'copy' : 'copies'} found): find ${r.findMs.toFixed(0)} ms in the worker, ${r.wallMs.toFixed(0)} ms from the drop to the outlines; main thread: longest gap ${r.tick.toFixed(1)} ms between 4-ms timer ticks (${r.ticks}), ${r.frame.toFixed(1)} ms between frames (${r.frames}); long tasks: ${r.longTasks.length ? r.longTasks.map((d) => `${d.toFixed(0)} ms`).join(', ') : 'none'}; longest of ${r.task.events} traced events ${r.task.cpuMs.toFixed(1)} ms of CPU (${r.task.wallMs.toFixed(1)} ms)`);
    }
    // What the page makes its main thread do (decoding, drawing) is the longest task's CPU time in the trace: the
    // same in every run, and checked in every run. A task's wall time, the timer's gaps and the frames' gaps add
    // what the VM's scheduler takes away (its 2 cores are shared by the worker's find, the browser's other
    // processes and other jobs): printed, their best of the three runs is the quiet host's figure.
    const least = (f) => Math.min(...runs.map(f));
    const most = (f) => Math.max(...runs.map(f));
    const cpu = most((r) => r.task.cpuMs);
    console.log(`# scene find: longest main-thread task ${cpu.toFixed(1)} ms of CPU (worst of 3 runs); longest block ${least((r) => r.tick).toFixed(1)} ms, frames at most ${least((r) => r.frame).toFixed(1)} ms apart (best of 3 runs); find ${least((r) => r.findMs).toFixed(0)}–${most((r) => r.findMs).toFixed(0)} ms in the worker, ${least((r) => r.wallMs).toFixed(0)}–${most((r) => r.wallMs).toFixed(0)} ms from the drop to the outlines`);
    // A find on the main thread would block it for the whole find in every run: the quietest run shows it did not.
    const quiet = runs.reduce((a, r) => (r.tick < a.tick ? r : a));
    for (const r of runs) assert.ok(r.findMs > 50, `the find took long enough to tell (${r.findMs.toFixed(0)} ms)`);
    assert.ok(quiet.tick < quiet.findMs / 2, `the find (${quiet.findMs.toFixed(0)} ms) ran off the main thread (longest gap ${quiet.tick.toFixed(1)} ms)`);
    // 16 ms, a frame's budget.
    assert.ok(cpu <= 16, `longest main-thread task ${cpu.toFixed(1)} ms of CPU`);
    // Long tasks are ≥ 50 ms of wall time by definition: none in the quietest run.
    assert.equal(least((r) => r.longTasks.length), 0, 'no long task on the main thread');
    await page.close();
  });

  test('no uncaught errors on the page', () => {
    assert.deepEqual(pageErrors, []);
  });
});
