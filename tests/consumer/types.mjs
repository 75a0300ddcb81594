// The shipped TypeScript types, proven: consumers that use every export and every result field as the README
// documents them (types/*.ts) are compiled with `tsc --strict --noEmit` (TypeScript, a devDependency) against the
// INSTALLED tarball's .d.ts, with skipLibCheck off (the .d.ts itself is checked), in the configurations users
// have: with and without the DOM lib, moduleResolution bundler and node16. Called by run.mjs.
import { execFile } from "node:child_process";
import { copyFileSync, mkdirSync, readdirSync, readFileSync, writeFileSync } from "node:fs";
import { join } from "node:path";
import { promisify } from "node:util";

const bundler = { module: "esnext", moduleResolution: "bundler", isolatedModules: true };
const node16 = { module: "node16", moduleResolution: "node16" };
/** name → compiler options and files. Each has its own libs, so each is one tsc run. */
const CONFIGS = {
  "DOM lib, moduleResolution bundler (a Vite app)": {
    options: { ...bundler, lib: ["es2022", "dom", "dom.iterable"], types: [] },
    files: ["common.ts", "dom.ts", "vite.ts"],
    viteTypes: true,
  },
  "DOM lib + esnext.disposable, moduleResolution node16": {
    options: { ...node16, lib: ["es2022", "esnext.disposable", "dom"], types: [] },
    files: ["common.ts", "dom.ts", "using.ts"],
  },
  "DOM lib, moduleResolution node10 (older projects: top-level `types`, no `exports`)": {
    options: { module: "esnext", moduleResolution: "node10", lib: ["es2022", "dom"], types: [] },
    files: ["common.ts", "dom.ts"],
  },
  "no DOM lib, @types/node, moduleResolution bundler": {
    options: { ...bundler, lib: ["es2022"], types: ["node"] },
    files: ["common.ts", "node.ts", "using.ts"],
  },
  "no DOM lib, @types/node, moduleResolution node16 (a Node project)": {
    options: { ...node16, lib: ["es2022"], types: ["node"] },
    files: ["common.ts", "node.ts", "using.ts"],
  },
  "webworker lib, moduleResolution bundler (a module worker)": {
    options: { ...bundler, lib: ["es2022", "webworker"], types: [] },
    files: ["common.ts", "worker.ts"],
  },
  "ES2022 lib alone, no @types (no ambient types at all)": {
    options: { ...bundler, lib: ["es2022"], types: [] },
    files: ["common.ts"],
  },
};

/** Runs every configuration in `project` (which has the tarball installed); reports through `check`. */
export async function checkTypes({ repo, project, installed, check }) {
  const dir = join(project, "ts");
  mkdirSync(dir, { recursive: true });
  const here = new URL("./types/", import.meta.url);
  const sources = readdirSync(here).filter((f) => f.endsWith(".ts"));
  for (const f of sources) copyFileSync(new URL(f, here), join(dir, f));
  const tsc = join(repo, "node_modules/typescript/bin/tsc");
  const version = JSON.parse(readFileSync(join(repo, "node_modules/typescript/package.json"), "utf8")).version;

  const runs = Object.entries(CONFIGS).map(([name, c], i) => {
    const compilerOptions = {
      strict: true,
      noEmit: true,
      skipLibCheck: false, // the installed .d.ts is checked …
      skipDefaultLibCheck: true, // … TypeScript's own lib.*.d.ts are not (a third of the time)
      target: "es2022",
      // @types/node (and vite/client) from the repo's devDependencies, as a project would have its own.
      typeRoots: [join(repo, "node_modules/@types"), ...(c.viteTypes ? [join(repo, "node_modules")] : [])],
      ...c.options,
    };
    const file = join(dir, `tsconfig.${i}.json`);
    writeFileSync(file, JSON.stringify({ compilerOptions, files: c.files }, null, 2));
    return { name, c, file };
  });
  // Two at a time: the machine has two cores.
  const results = [];
  const queue = [...runs];
  await Promise.all(
    [0, 1].map(async () => {
      for (let r; (r = queue.shift()); ) {
        const t0 = performance.now();
        const out = await promisify(execFile)(process.execPath, [tsc, "-p", r.file], { cwd: dir }).then(
          () => "",
          (e) => `${e.stdout}${e.stderr}`.trim() || String(e),
        );
        results.push({ ...r, out, ms: performance.now() - t0 });
      }
    }),
  );
  for (const r of runs.map((r) => results.find((x) => x.file === r.file))) {
    check(r.out === "", `types: tsc ${version} --strict compiles ${r.c.files.join(", ")} — ${r.name} (${(r.ms / 1000).toFixed(1)} s)${r.out ? `\n${r.out}` : ""}`);
  }

  // The consumers use every export of the .d.ts and every member of its classes (so none goes unchecked).
  const dts = readFileSync(join(installed, "ga_orient.d.ts"), "utf8");
  const code = sources.map((f) => readFileSync(new URL(f, here), "utf8")).join("\n");
  const exported = [...dts.matchAll(/^export (?:declare )?(?:function|class|const) (\w+)/gm)].map((m) => m[1]);
  const members = [...dts.matchAll(/^export class \w+ \{([\s\S]*?)^\}/gm)].flatMap((m) =>
    [...m[1].matchAll(/^ {4}(?:readonly )?(\w+)\s*[(:]/gm)].map((x) => x[1]).filter((n) => n !== "constructor"),
  );
  // … and of ga-orient/worker (hand-written): its functions and the client's methods.
  const workerDts = readFileSync(join(installed, "worker.d.ts"), "utf8");
  const workerExports = [...workerDts.matchAll(/^export (?:declare )?(?:function|class|const|interface|type) (\w+)/gm)].map((m) => m[1]);
  const clientMembers = [...workerDts.matchAll(/^export interface WorkerClient \{([\s\S]*?)^\}/gm)].flatMap((m) => [...m[1].matchAll(/^ {2}(\w+)\(/gm)].map((x) => x[1]));
  const unused = [
    ...[...exported, ...workerExports].filter((n) => !new RegExp(`\\b${n}\\b`).test(code)),
    ...clientMembers.filter((n) => !new RegExp(`\\.${n}\\b`).test(code)).map((n) => `client.${n}`),
    ...members.filter((n) => !new RegExp(`\\.${n}\\b`).test(code)).map((n) => `.${n}`),
  ];
  check(exported.length > 5 && clientMembers.length === 11 && unused.length === 0, `types: the consumers use all ${exported.length} exports and ${members.length} class members, and ga-orient/worker's ${workerExports.length} exports and ${clientMembers.length} client methods${unused.length ? `; unused: ${unused.join(", ")}` : ""}`);
  // Every class is Disposable (wasm-bindgen's [Symbol.dispose], = free), and `using` it compiles (using.ts).
  for (const [, name, body] of dts.matchAll(/^export class (\w+) \{([\s\S]*?)^\}/gm)) {
    const ok = /\[Symbol\.dispose\]\(\): void/.test(body) && new RegExp(`^\\s*using \\w+ = new ${name}\\b`, "m").test(code);
    check(ok, `types: ${name} is Disposable: \`using x = new ${name}(…)\` compiles (where the lib has Disposable)`);
  }
}
