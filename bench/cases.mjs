// The shared cases.csv format, read once for every benchmark script: each row as an object keyed by the header,
// quoted fields honoured (Python's csv module quotes fields that contain commas).
import { readFileSync } from "node:fs";

function fields(line) {
  const out = [];
  let cur = "";
  let quoted = false;
  for (let i = 0; i < line.length; i++) {
    const c = line[i];
    if (c === '"' && quoted && line[i + 1] === '"') (cur += '"'), i++;
    else if (c === '"') quoted = !quoted;
    else if (c === "," && !quoted) out.push(cur), (cur = "");
    else cur += c;
  }
  out.push(cur);
  return out;
}

/** All rows of a cases CSV as objects (values are strings). */
export function readCases(csvPath) {
  const [header, ...rows] = readFileSync(csvPath, "utf8").split(/\r?\n/).filter((l) => l.trim());
  const cols = fields(header);
  return rows.map((l) => Object.fromEntries(fields(l).map((v, i) => [cols[i], v])));
}
