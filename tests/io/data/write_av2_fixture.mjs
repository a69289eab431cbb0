// Writes a tiny Argoverse 2 sensor log (tests/io/data/av2-log/) for tests/io/sweep_log_test.cpp with the Apache
// Arrow JavaScript implementation, an independent Feather writer. Run once and check the output in; the test
// asserts the values written here.
//
//   npm install --prefix /tmp/arrowjs apache-arrow
//   node tests/io/data/write_av2_fixture.mjs /tmp/arrowjs
//
// The log: two sweeps 0.1 s apart (float16 x y z as the real logs store them), the ego poses (the vehicle drives
// 1 m forward and 0.2 m left while turning 0.1 rad) and two annotated cuboids at the first sweep: a car (track
// "car-1", 4 x 2 x 1.5 m at (5, 2, 0.5)) that moves to (5.8, 1.9, 0.5) and turns 0.02 rad by the second sweep,
// and a pedestrian (track "ped-1", 1 x 1 x 2 m at (-3, -3, 1)) that has no cuboid at the second sweep.

import { createRequire } from 'node:module';
import { mkdirSync, writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const arrowDir = resolve(process.argv[2] ?? '/tmp/arrowjs');
const require = createRequire(join(arrowDir, 'package.json'));
const {
  Field, Float16, Float32, Float64, Int64, RecordBatch, Schema, Struct, Table, Uint8, Uint32, Utf8, makeData,
  tableToIPC, vectorFromArray,
} = require('apache-arrow');

const root = join(dirname(fileURLToPath(import.meta.url)), 'av2-log');
mkdirSync(join(root, 'sensors', 'lidar'), { recursive: true });

const write = (path, fields, columns) => {
  const schema = new Schema(fields);
  const length = columns[0].length;
  const struct = makeData({ type: new Struct(schema.fields), length, children: columns });
  const bytes = tableToIPC(new Table([new RecordBatch(schema, struct)]), 'file');
  writeFileSync(path, bytes);
  console.log(`${path}: ${length} rows, ${bytes.length} bytes`);
};

// IEEE half-precision bits of a value that half precision represents exactly (normal numbers and zero).
const half = (v) => {
  if (v === 0) return 0;
  const sign = v < 0 ? 0x8000 : 0;
  const a = Math.abs(v);
  const e = Math.floor(Math.log2(a));
  const m = Math.round((a / 2 ** e - 1) * 1024);
  if (m >= 1024 || e < -14 || e > 15) throw new Error(`${v} is not an exact normal half`);
  return sign | ((e + 15) << 10) | m;
};

const sweep = (name, points, intensity) => {
  const column = (k) => makeData({ type: new Float16(), data: new Uint16Array(points.map((p) => half(p[k]))) });
  write(join(root, 'sensors', 'lidar', name), [
    new Field('x', new Float16(), false), new Field('y', new Float16(), false), new Field('z', new Float16(), false),
    new Field('intensity', new Uint8(), false), new Field('laser_number', new Uint8(), false),
    new Field('offset_ns', new Uint32(), false),
  ], [
    column(0), column(1), column(2),
    makeData({ type: new Uint8(), data: new Uint8Array(intensity) }),
    makeData({ type: new Uint8(), data: new Uint8Array(points.map((_, i) => i % 32)) }),
    makeData({ type: new Uint32(), data: new Uint32Array(points.map((_, i) => 1000 * i)) }),
  ]);
};

// Frame 1: background, two car points, a car point in the 0.1 m margin of the enlarged box, a point just beyond
// it, a pedestrian point.
sweep('1000000000.feather', [
  [10, 0, 0.5], [5, 2, 0.5], [5.5, 2.5, 0.25], [7.0625, 2, 0.5], [7.25, 2, 0.5], [-3, -3, 0.5],
], [1, 2, 3, 4, 5, 6]);
sweep('1100000000.feather', [[9, 0, 0.5], [5.75, 2, 0.5], [-3, -3, 0.5]], [7, 8, 9]);

const f64 = (values) => makeData({ type: new Float64(), data: new Float64Array(values) });
const f32 = (values) => makeData({ type: new Float32(), data: new Float32Array(values) });
const i64 = (values) => makeData({ type: new Int64(), data: new BigInt64Array(values) });
const poseFields = ['qw', 'qx', 'qy', 'qz', 'tx_m', 'ty_m', 'tz_m'].map((n) => new Field(n, new Float64(), false));

write(join(root, 'city_SE3_egovehicle.feather'), [new Field('timestamp_ns', new Int64(), false), ...poseFields], [
  i64([1000000000n, 1100000000n]),
  f64([1, Math.cos(0.05)]), f64([0, 0]), f64([0, 0]), f64([0, Math.sin(0.05)]),
  f64([100, 101]), f64([50, 50.2]), f64([0, 0]),
]);

write(join(root, 'annotations.feather'), [
  new Field('timestamp_ns', new Int64(), false), new Field('track_uuid', new Utf8(), false),
  new Field('category', new Utf8(), false), new Field('length_m', new Float32(), false),
  new Field('width_m', new Float32(), false), new Field('height_m', new Float32(), false), ...poseFields,
  new Field('num_interior_pts', new Int64(), false),
], [
  i64([1000000000n, 1000000000n, 1100000000n]),
  vectorFromArray(['car-1', 'ped-1', 'car-1'], new Utf8()).data[0],
  vectorFromArray(['REGULAR_VEHICLE', 'PEDESTRIAN', 'REGULAR_VEHICLE'], new Utf8()).data[0],
  f32([4, 1, 4]), f32([2, 1, 2]), f32([1.5, 2, 1.5]),
  f64([1, 1, Math.cos(0.01)]), f64([0, 0, 0]), f64([0, 0, 0]), f64([0, 0, Math.sin(0.01)]),
  f64([5, -3, 5.8]), f64([2, -3, 1.9]), f64([0.5, 1, 0.5]),
  i64([3n, 1n, 1n]),
]);
