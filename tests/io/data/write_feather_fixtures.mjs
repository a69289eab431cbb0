// Writes the Arrow IPC fixtures of tests/io/feather_test.cpp with the
// Apache Arrow JavaScript implementation, an independent writer. Run once and
// check the output in; the test asserts the exact values written here.
//
//   npm install --prefix /tmp/arrowjs apache-arrow
//   node tests/io/data/write_feather_fixtures.mjs /tmp/arrowjs
//
// Output goes next to this script. apache-arrow 21.2.0 wrote the checked-in files.

import { createRequire } from 'node:module';
import { writeFileSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const arrowDir = resolve(process.argv[2] ?? '/tmp/arrowjs');
const require = createRequire(join(arrowDir, 'package.json'));
const {
  Bool, Dictionary, Field, Float16, Float32, Float64, Int8, Int16, Int32, Int64, LargeUtf8, List, RecordBatch,
  Schema, Struct, Table, TimestampNanosecond, Uint8, Uint16, Uint32, Uint64, Utf8, makeData, tableToIPC, vectorFromArray,
} = require('apache-arrow');

const out = dirname(fileURLToPath(import.meta.url));
const write = (name, table, format = 'file') => {
  const bytes = tableToIPC(table, format);
  writeFileSync(join(out, name), bytes);
  console.log(`${name}: ${table.numRows} rows in ${table.batches.length} batch(es), ${bytes.length} bytes`);
};

// Validity bitmap (LSB first) from a list of booleans.
const bitmap = (valid) => {
  const bits = new Uint8Array(Math.ceil(valid.length / 8));
  valid.forEach((v, i) => { if (v) bits[i >> 3] |= 1 << (i & 7); });
  return bits;
};

// A LiDAR-like sweep: float32 xyz, uint8 intensity, int64 nanosecond timestamps.
{
  const schema = new Schema([
    new Field('x', new Float32(), false), new Field('y', new Float32(), false), new Field('z', new Float32(), false),
    new Field('intensity', new Uint8(), false), new Field('timestamp', new TimestampNanosecond(), false),
    new Field('frame', new Int64(), false),
  ]);
  const data = [
    makeData({ type: new Float32(), data: new Float32Array([0.5, -1.25, 3, 0.1]) }),
    makeData({ type: new Float32(), data: new Float32Array([1, 2, 3, 4]) }),
    makeData({ type: new Float32(), data: new Float32Array([-0.5, 0, 0.25, 7.75]) }),
    makeData({ type: new Uint8(), data: new Uint8Array([0, 17, 128, 255]) }),
    makeData({
      type: new TimestampNanosecond(),
      data: new BigInt64Array([1700000000000000000n, 1700000000100000000n, 1700000000200000001n, -1n]),
    }),
    makeData({ type: new Int64(), data: new BigInt64Array([-1n, 0n, 4611686018427387904n, -9223372036854775808n]) }),
  ];
  const struct = makeData({ type: new Struct(schema.fields), length: 4, children: data });
  write('sweep.feather', new Table([new RecordBatch(schema, struct)]));
}

// One column of every supported scalar type, 9 rows, nulls in the nullable ones.
{
  const n = 9;
  const valid = [true, true, true, true, true, true, true, true, false];
  const half = new Uint16Array([0x3c00, 0xc100, 0x7bff, 0x0001, 0x03ff, 0x7c00, 0xfc00, 0x7e00, 0x0000]);
  const columns = {
    h: makeData({ type: new Float16(), length: n, nullCount: 1, nullBitmap: bitmap(valid), data: half }),
    i8: vectorFromArray([-128, 127, 0, -1, 1, 2, 3, 4, null], new Int8()).data[0],
    i16: vectorFromArray([-32768, 32767, 0, -1, 1, 2, 3, 4, 5], new Int16()).data[0],
    i32: vectorFromArray([-2147483648, 2147483647, 0, -1, 1, 2, 3, 4, 5], new Int32()).data[0],
    i64: makeData({
      type: new Int64(),
      data: new BigInt64Array([-9223372036854775808n, 9223372036854775807n, 0n, -1n, 1n, 2n, 3n, 4n, 5n]),
    }),
    u16: vectorFromArray([0, 65535, 1, 2, 3, 4, 5, 6, 7], new Uint16()).data[0],
    u32: vectorFromArray([0, 4294967295, 1, 2, 3, 4, 5, 6, 7], new Uint32()).data[0],
    u64: makeData({
      type: new Uint64(),
      data: new BigUint64Array([0n, 1n, 9223372036854775807n, 9223372036854775808n, 18446744073709551615n,
        2n, 3n, 4n, 5n]),
    }),
    f64: vectorFromArray([0.1, -1e300, 0, -0, 1.5, 2.5, 3.5, 4.5, null], new Float64()).data[0],
    flag: vectorFromArray([true, false, null, true, true, false, false, true, true], new Bool()).data[0],
    name: vectorFromArray(['a', '', null, 'h\u00e9llo', 'lidar', 'x', 'yy', 'zzz', 'end'], new Utf8()).data[0],
    big: vectorFromArray(['large', null, '', 'utf8', 'v', 'w', 'x', 'y', 'z'], new LargeUtf8()).data[0],
  };
  const fields = Object.entries(columns).map(([k, d]) => new Field(k, d.type, true));
  const schema = new Schema(fields);
  const struct = makeData({
    type: new Struct(fields), length: n, children: Object.values(columns),
  });
  write('types.feather', new Table([new RecordBatch(schema, struct)]));
}

// Three record batches (2, 3 and 1 rows) of the same schema, as a file and as a stream.
{
  const batch = (ids, labels, flags) => new Table({
    id: vectorFromArray(ids, new Int32()),
    label: vectorFromArray(labels, new Utf8()),
    flag: vectorFromArray(flags, new Bool()),
  });
  const table = batch([1, 2], ['one', 'two'], [true, false])
    .concat(batch([3, 4, 5], ['three', null, 'five'], [false, true, true]), batch([6], ['six'], [null]));
  write('batches.feather', table);
  write('batches.arrows', table, 'stream');
}

// No rows.
write('empty.feather', new Table({ x: vectorFromArray([], new Float32()) }));

// Unsupported column types: a list and a dictionary-encoded string column.
write('list.feather', new Table({
  n: vectorFromArray([1, 2], new Int32()),
  pts: vectorFromArray([[1, 2], [3]], new List(new Field('item', new Float32(), true))),
}));
write('dictionary.feather', new Table({
  cls: vectorFromArray(['car', 'tree', 'car'], new Dictionary(new Utf8(), new Int32())),
}));
