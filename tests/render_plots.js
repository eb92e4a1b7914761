// Render every Vega-Lite plot of a `dvc plots show` page to SVG with the page's own inlined scripts, in node,
// without a network: node tests/render_plots.js dvc_plots/index.html -> JSON {plots, rendered, empty, errors, cdn}.
// Used by tests/test_plots_offline.py (skipped where node is missing).
"use strict";
const fs = require("fs");
const vm = require("vm");

const html = fs.readFileSync(process.argv[2], "utf8");
const scripts = [...html.matchAll(/<script type="text\/javascript">\/\* (vega[\w-]*) [\d.]+ \*\/\n([\s\S]*?)\n    <\/script>/g)];
const sandbox = { console, setTimeout, clearTimeout, setInterval, clearInterval };
sandbox.globalThis = sandbox;
sandbox.self = sandbox;
vm.createContext(sandbox);
for (const [, , code] of scripts) vm.runInContext(code, sandbox);
const specs = [...html.matchAll(/var spec = (\{[\s\S]*?\});\n\s*vegaEmbed/g)].map((m) => JSON.parse(m[1]));

(async () => {
  const out = { libraries: scripts.map((s) => s[1]), plots: specs.length, rendered: 0, empty: 0, errors: [],
                cdn: /<script[^>]+src=["']https?:/.test(html) };
  for (const spec of specs) {
    if (Object.keys(spec).length === 0) { out.empty += 1; continue; }  // its data file is missing: DVC says which
    try {
      const vg = sandbox.vegaLite.compile(spec).spec;
      const view = new sandbox.vega.View(sandbox.vega.parse(vg), { renderer: "none" });
      const svg = await view.toSVG();
      if (svg.includes("<svg") && svg.length > 500) out.rendered += 1;
      else out.errors.push(`${spec.title && spec.title.text || spec.title}: empty SVG`);
    } catch (e) {
      out.errors.push(`${JSON.stringify(spec.title)}: ${e.message}`);
    }
  }
  console.log(JSON.stringify(out));
})();
