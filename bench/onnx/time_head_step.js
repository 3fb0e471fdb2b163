// Times the exported denoising-head step (export_head_step.py) in ONNX
// Runtime's CPU provider, with full graph optimisation, for each thread
// count given, and checks its output against the PyTorch reference's.
//
//   node bench/onnx/time_head_step.js DIR [--runs N] [--threads 1,2]
//
// onnxruntime-node must be resolvable (NODE_PATH=<dir>/node_modules after
// `ONNXRUNTIME_NODE_INSTALL=skip npm install onnxruntime-node` in <dir>).
// Prints one JSON object: per thread count the median / p99 / max ms of
// `runs` calls after 3 warm-up calls, and the largest |ORT - torch|.
'use strict';
const fs = require('fs');
const path = require('path');
const ort = require('onnxruntime-node');

function readInput(dir, spec) {
  const buf = fs.readFileSync(path.join(dir, spec.file));
  const bytes = new Uint8Array(buf.buffer, buf.byteOffset, buf.byteLength).slice();
  const data = spec.dtype === 'int64' ? new BigInt64Array(bytes.buffer) : new Float32Array(bytes.buffer);
  return new ort.Tensor(spec.dtype === 'int64' ? 'int64' : 'float32', data, spec.shape);
}

function percentile(sorted, q) {
  return sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))];
}

async function main() {
  const args = process.argv.slice(2);
  const dir = args[0];
  let runs = 20;
  let threads = [1, 2];
  for (let i = 1; i < args.length; i += 2) {
    if (args[i] === '--runs') runs = parseInt(args[i + 1], 10);
    else if (args[i] === '--threads') threads = args[i + 1].split(',').map((t) => parseInt(t, 10));
    else throw new Error(`unknown argument ${args[i]}`);
  }
  const manifest = JSON.parse(fs.readFileSync(path.join(dir, 'inputs.json'), 'utf8'));
  const feeds = {};
  for (const spec of manifest.inputs) feeds[spec.name] = readInput(dir, spec);
  const tb = fs.readFileSync(path.join(dir, 'torch_output.bin'));
  const expected = new Float32Array(new Uint8Array(tb.buffer, tb.byteOffset, tb.byteLength).slice().buffer);
  const out = { onnxruntime: ort.env.versions.common, runs, threads: {} };
  for (const t of threads) {
    const session = await ort.InferenceSession.create(path.join(dir, 'head_step.onnx'), {
      executionProviders: ['cpu'],
      graphOptimizationLevel: 'all',
      intraOpNumThreads: t,
      interOpNumThreads: 1,
      executionMode: 'sequential',
    });
    let result;
    for (let i = 0; i < 3; ++i) result = await session.run(feeds);
    const times = [];
    for (let i = 0; i < runs; ++i) {
      const t0 = process.hrtime.bigint();
      result = await session.run(feeds);
      times.push(Number(process.hrtime.bigint() - t0) / 1e6);
    }
    const eps = result.eps.data;
    let diff = 0;
    for (let i = 0; i < expected.length; ++i) diff = Math.max(diff, Math.abs(eps[i] - expected[i]));
    times.sort((a, b) => a - b);
    out.threads[t] = {
      median_ms: percentile(times, 0.5), p99_ms: percentile(times, 0.99), max_ms: times[times.length - 1],
      max_abs_diff_vs_torch: diff,
    };
    await session.release();
  }
  console.log(JSON.stringify(out));
}

main().catch((e) => {
  console.error(`time_head_step.js: ${e.message}`);
  process.exit(1);
});
