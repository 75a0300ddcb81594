// Drawing only: every function here renders numbers or pixels that the library reported.

const COLORS = {
  ink: '#111827',
  muted: '#6b7280',
  grid: '#e5e7eb',
  accent: '#0f766e',
  dot: 'rgba(20, 184, 166, 0.75)',
  best: '#f59e0b',
  truth: '#7c3aed',
  mean: '#94a3b8',
  found: '#14b8a6',
};
const FONT = '600 30px system-ui, -apple-system, "Segoe UI", Roboto, sans-serif';
const SMALL = '500 27px system-ui, -apple-system, "Segoe UI", Roboto, sans-serif';

/** Puts an RGBA image ({width, height, data}) on a canvas at its own size (CSS scales it). */
export function drawImage(canvas, image) {
  if (!image || !image.width || !image.height) return clear(canvas);
  canvas.width = image.width;
  canvas.height = image.height;
  const data = image.data instanceof Uint8ClampedArray ? image.data : new Uint8ClampedArray(image.data);
  canvas.getContext('2d').putImageData(new ImageData(data, image.width, image.height), 0, 0);
}

export function clear(canvas) {
  canvas.getContext('2d').clearRect(0, 0, canvas.width, canvas.height);
}

/** A dark canvas with a short note, for views that have nothing to show yet. */
export function placeholder(canvas, text) {
  canvas.width = 600;
  canvas.height = 600;
  const g = canvas.getContext('2d');
  g.fillStyle = '#000';
  g.fillRect(0, 0, 600, 600);
  g.fillStyle = '#9ca3af';
  g.font = SMALL;
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  g.fillText(text, 300, 300);
}

// Screen point of a CCW angle (0° at the right, y down on screen).
const polar = (cx, cy, r, deg) => [cx + r * Math.cos((deg * Math.PI) / 180), cy - r * Math.sin((deg * Math.PI) / 180)];

/**
 * The population on an angle dial: each chromosome a dot at its angle, radius growing with fitness; the best
 * highlighted; the true angle (when known) as a violet hand.
 */
export function drawDial(canvas, report, truthDeg) {
  const size = 720;
  if (canvas.width !== size) { canvas.width = size; canvas.height = size; }
  const g = canvas.getContext('2d');
  const c = size / 2;
  const R = size / 2 - 86;
  g.clearRect(0, 0, size, size);

  // Rings at fitness 0, 0.5, 1 and ticks every 30°.
  g.strokeStyle = COLORS.grid;
  g.lineWidth = 2;
  for (const f of [0, 0.5, 1]) {
    g.beginPath();
    g.arc(c, c, radiusOf(R, f), 0, Math.PI * 2);
    g.stroke();
  }
  g.font = SMALL;
  g.fillStyle = COLORS.muted;
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  for (let a = 0; a < 360; a += 30) {
    const [x1, y1] = polar(c, c, R, a);
    const [x2, y2] = polar(c, c, R + (a % 90 === 0 ? 16 : 9), a);
    g.strokeStyle = a % 90 === 0 ? COLORS.muted : '#cbd2dc';
    g.beginPath(); g.moveTo(x1, y1); g.lineTo(x2, y2); g.stroke();
    const [tx, ty] = polar(c, c, R + 52, a);
    g.fillStyle = a % 90 === 0 ? COLORS.ink : COLORS.muted;
    g.font = a % 90 === 0 ? FONT : SMALL;
    g.fillText(`${a}°`, tx, ty);
  }
  if (Number.isFinite(truthDeg)) hand(g, c, R + 6, truthDeg, COLORS.truth, 4, [14, 10]);

  if (report) {
    const { angles, fitnesses } = report;
    for (let i = 0; i < angles.length; i++) {
      const [x, y] = polar(c, c, radiusOf(R, fitnesses[i]), angles[i]);
      g.fillStyle = COLORS.dot;
      g.strokeStyle = '#fff';
      g.lineWidth = 2;
      g.beginPath(); g.arc(x, y, 11, 0, Math.PI * 2); g.fill(); g.stroke();
    }
    hand(g, c, radiusOf(R, report.bestFitness), report.bestAngleDeg, COLORS.best, 6);
    const [bx, by] = polar(c, c, radiusOf(R, report.bestFitness), report.bestAngleDeg);
    g.fillStyle = COLORS.best;
    g.strokeStyle = COLORS.ink;
    g.lineWidth = 3;
    g.beginPath(); g.arc(bx, by, 17, 0, Math.PI * 2); g.fill(); g.stroke();
  }
  g.fillStyle = COLORS.ink;
  g.beginPath(); g.arc(c, c, 7, 0, Math.PI * 2); g.fill();
  g.font = '700 52px system-ui, sans-serif';
  g.fillStyle = COLORS.ink;
  g.textAlign = 'center';
  g.fillText(report ? `${report.bestAngleDeg.toFixed(1)}°` : 'CCW', c, c + 62);
}

const radiusOf = (R, fitness) => R * (0.3 + 0.7 * Math.min(1, Math.max(0, fitness)));

function hand(g, c, r, deg, color, width, dash = []) {
  const [x, y] = polar(c, c, r, deg);
  g.save();
  g.strokeStyle = color;
  g.lineWidth = width;
  g.lineCap = 'round';
  g.setLineDash(dash);
  g.beginPath(); g.moveTo(c, c); g.lineTo(x, y); g.stroke();
  g.restore();
}

/** Best (solid) and mean (dashed) fitness per generation. */
export function drawChart(canvas, history, limit) {
  const W = 1000, H = 560;
  if (canvas.width !== W) { canvas.width = W; canvas.height = H; }
  const g = canvas.getContext('2d');
  g.clearRect(0, 0, W, H);
  const left = 112, right = 30, top = 30, bottom = 100;
  const w = W - left - right, h = H - top - bottom;
  const n = Math.max(limit || 0, history.length ? history[history.length - 1].generation : 0, 2);
  let lo = 0;
  if (history.length) {
    const min = Math.min(...history.map((r) => Math.min(r.meanFitness, r.bestFitness)));
    lo = Math.max(0, Math.floor(min * 10 - 1e-9) / 10);
  }
  const x = (gen) => left + ((gen - 1) / (n - 1)) * w;
  const y = (f) => top + (1 - (f - lo) / (1 - lo)) * h;

  g.font = SMALL;
  g.textBaseline = 'middle';
  g.lineWidth = 2;
  const tick = 1 - lo > 0.6 ? 0.2 : 0.1;
  for (let f = 1; f >= lo - 1e-9; f -= tick) {
    g.strokeStyle = COLORS.grid;
    g.beginPath(); g.moveTo(left, y(f)); g.lineTo(W - right, y(f)); g.stroke();
    g.fillStyle = COLORS.muted;
    g.textAlign = 'right';
    g.fillText(f.toFixed(1), left - 14, y(f));
  }
  g.textAlign = 'center';
  g.textBaseline = 'top';
  const stepX = niceStep(n);
  for (let gen = 1; gen <= n; gen += gen === 1 && stepX > 1 ? stepX - 1 : stepX) {
    g.fillStyle = COLORS.muted;
    g.fillText(String(gen), x(gen), top + h + 12);
  }
  g.fillStyle = COLORS.ink;
  g.font = FONT;
  g.fillText('generation', left + w / 2, H - 42);
  g.save();
  g.translate(28, top + h / 2);
  g.rotate(-Math.PI / 2);
  g.textBaseline = 'middle';
  g.fillText('fitness', 0, 0);
  g.restore();

  if (!history.length) {
    g.fillStyle = COLORS.muted;
    g.font = SMALL;
    g.textBaseline = 'middle';
    g.fillText('Press Run to watch the generations evolve', left + w / 2, top + h / 2);
    return;
  }
  line(g, history, x, y, 'meanFitness', COLORS.mean, 4, [12, 9]);
  line(g, history, x, y, 'bestFitness', COLORS.accent, 5, []);
  const last = history[history.length - 1];
  g.fillStyle = COLORS.accent;
  g.beginPath(); g.arc(x(last.generation), y(last.bestFitness), 8, 0, Math.PI * 2); g.fill();
}

function line(g, history, x, y, key, color, width, dash) {
  g.save();
  g.strokeStyle = color;
  g.lineWidth = width;
  g.lineJoin = 'round';
  g.setLineDash(dash);
  g.beginPath();
  history.forEach((r, i) => (i ? g.lineTo(x(r.generation), y(r[key])) : g.moveTo(x(r.generation), y(r[key]))));
  if (history.length === 1) g.lineTo(x(history[0].generation) + 4, y(history[0][key]));
  g.stroke();
  g.restore();
}

function niceStep(n) {
  for (const s of [1, 2, 5, 10, 20, 25, 50, 100, 200, 500, 1000, 2000, 5000, 10000]) if (n / s <= 10) return s;
  return Math.ceil(n / 10);
}

/**
 * An RGBA image with boxes on it (in the image's pixels): `boxes` = [{ x, y, width, height, color, dashed }].
 * The found object's box and a region of interest are drawn this way.
 */
export function drawImageWithBoxes(canvas, image, boxes) {
  drawImage(canvas, image);
  if (!image?.width) return;
  const g = canvas.getContext('2d');
  const line = Math.max(2, Math.round(Math.max(image.width, image.height) / 250));
  for (const b of boxes) {
    if (!b) continue;
    g.save();
    g.strokeStyle = b.color;
    g.lineWidth = line;
    if (b.dashed) g.setLineDash([4 * line, 3 * line]);
    g.strokeRect(b.x, b.y, b.width, b.height);
    g.restore();
  }
}

/**
 * An RGBA image with outlines on it (in the image's pixels): `outlines` = [{ corners: [[x, y], …], label }], each a
 * closed polygon with its label in a dark tag above its highest corner. The copies found in a scene are drawn so.
 */
export function drawOutlines(canvas, image, outlines) {
  drawImage(canvas, image);
  if (!image?.width) return;
  const g = canvas.getContext('2d');
  const unit = Math.max(1, Math.max(image.width, image.height) / 500);
  const pad = 4 * unit;
  const tall = 18 * unit;
  g.lineWidth = 2 * unit;
  g.lineJoin = 'round';
  g.font = `600 ${Math.round(12 * unit)}px system-ui, -apple-system, "Segoe UI", Roboto, sans-serif`;
  g.textBaseline = 'middle';
  for (const { corners, label } of outlines) {
    g.strokeStyle = COLORS.found;
    g.beginPath();
    corners.forEach(([x, y], i) => (i ? g.lineTo(x, y) : g.moveTo(x, y)));
    g.closePath();
    g.stroke();
    const [tx, ty] = corners.reduce((a, b) => (b[1] < a[1] ? b : a));
    const wide = g.measureText(label).width + 2 * pad;
    const x = Math.min(Math.max(0, tx - wide / 2), image.width - wide);
    const y = Math.min(Math.max(0, ty - tall - pad), image.height - tall);
    g.fillStyle = 'rgba(17, 24, 39, 0.85)';
    g.fillRect(x, y, wide, tall);
    g.fillStyle = '#fff';
    g.fillText(label, x + pad, y + tall / 2);
  }
}

/** The image pixel under a pointer event on a canvas drawn with `object-fit: contain`. */
export function canvasPoint(canvas, event) {
  const r = canvas.getBoundingClientRect();
  const scale = Math.min(r.width / canvas.width, r.height / canvas.height);
  const ox = (r.width - canvas.width * scale) / 2;
  const oy = (r.height - canvas.height * scale) / 2;
  return {
    x: Math.min(canvas.width, Math.max(0, (event.clientX - r.left - ox) / scale)),
    y: Math.min(canvas.height, Math.max(0, (event.clientY - r.top - oy) / scale)),
  };
}
