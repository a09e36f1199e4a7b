// Runs one official demo page's script in Node, unchanged, and prints its canvas.
//
// Usage: node canvas-harness.js DEMO_SCRIPT.js [INTERACTION.js]
//
// The demos draw into an ImageData obtained from a 2D canvas context and show
// it with putImageData.  This file stands in for the browser with the least
// it can: a document whose getElementById returns a canvas (its width and
// height as the page's <canvas> tag gives them) or a plain element with a
// value, a 2D context whose ImageData holds a real Uint8ClampedArray (so the
// demos' colour values are clamped and rounded exactly as a browser does),
// and a setTimeout that runs its callback once the current script is done.
//
// INTERACTION, if given, is run afterwards in the same global scope: what a
// reader would do with the page's controls (e.g. call SetShadowEpsilon(0)).
// The bytes of the last putImageData are written to standard output: a line
// "WIDTH HEIGHT" and then the raw RGBA bytes, row 0 first.

"use strict";

const fs = require("fs");
const vm = require("vm");

const [scriptPath, interactionPath] = process.argv.slice(2);
const size = JSON.parse(process.env.CANVAS_SIZE || "[600, 600]");
const values = JSON.parse(process.env.ELEMENT_VALUES || "{}");

let shown = null;
const timers = [];

const canvas = {
  width: size[0],
  height: size[1],
  getContext(kind) {
    if (kind !== "2d") throw new Error(`the harness has no ${kind} context`);
    return {
      getImageData(x, y, width, height) {
        return { width, height, data: new Uint8ClampedArray(4 * width * height) };
      },
      putImageData(image) {
        shown = { width: image.width, height: image.height, data: Uint8ClampedArray.from(image.data) };
      },
    };
  },
};

const elements = { canvas };
const document = {
  getElementById(id) {
    if (!(id in elements)) elements[id] = { id, value: values[id] };
    return elements[id];
  },
};

const context = vm.createContext({
  document,
  Math,
  Infinity,
  console,
  setTimeout(callback) { timers.push(callback); },
});

function run(path) {
  vm.runInContext(fs.readFileSync(path, "utf8"), context, { filename: path });
  while (timers.length) timers.shift()();
}

run(scriptPath);
if (interactionPath) run(interactionPath);
if (shown === null) throw new Error("the demo never called putImageData");
process.stdout.write(`${shown.width} ${shown.height}\n`);
process.stdout.write(Buffer.from(shown.data.buffer));
