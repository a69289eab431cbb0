#!/usr/bin/env python3
"""Markdown table of an `eval --journal` file: three-way EPE, its three categories, EPE3D and seconds per pair
for every method, point-weighted over the pairs from the journal's exact sums.

    python3 journal_md.py journal.jsonl
"""
import json
import sys


def add(a, b):
    return [x + y for x, y in zip(a, b)]


def main(path):
    lines = open(path).read().splitlines()
    header = json.loads(lines[0])
    records = [json.loads(line) for line in lines[1:]]
    short = lambda n: n.replace('flownet3d-flying-small.pt', 'shipped model').replace('r7-best.pt', 'r7')
    print(f"| {len(records)} nuscenes-like test pairs | 3-way | FD | FS | BS | EPE3D | s/pair |")
    print("|---|---|---|---|---|---|---|")
    for j, name in enumerate(header['methods']):
        # sums are [count, epe_sum, acc05, acc10, outliers]; three_way[0] holds FD, FS, BS, BD (all points)
        cats = [[0] * 5 for _ in range(4)]
        every = [0] * 5
        seconds = 0.0
        for r in records:
            score = r['scores'][j]
            scene = score['scene']
            seconds += score['seconds']
            every = add(every, scene['all'])
            if 'three_way' in scene:
                for c in range(4):
                    cats[c] = add(cats[c], scene['three_way'][0][c])
        epe = [c[1] / c[0] if c[0] else None for c in cats]
        used = [x for x in epe[:3] if x is not None]
        three_way = sum(used) / len(used)
        print(f"| {short(name)} | {three_way:.4f} | {epe[0]:.4f} | {epe[1]:.4f} | {epe[2]:.4f} | "
              f"{every[1] / every[0]:.4f} | {seconds / len(records):.2f} |")


if __name__ == '__main__':
    main(sys.argv[1])
