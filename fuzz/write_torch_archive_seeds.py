#!/usr/bin/env python3
"""Writes the seed corpus of fuzz_torch_archive from a sceneflow model file, with Python's own zip writer.

    python3 fuzz/write_torch_archive_seeds.py models/flownet3d-flying-small.pt fuzz/corpus/torch_archive

Seeds stay small: the pickles and code of the model are kept, its tensor storages are cut to four.
"""
import sys
import zipfile


def main(model, out):
    with zipfile.ZipFile(model) as z:
        members = [(i.filename, z.read(i.filename)) for i in z.infolist()]
    kept = [(n, b) for n, b in members if "/data/" not in n or n.rsplit("/", 1)[1] in ("0", "1", "2", "3")]

    def write(path, items):
        with zipfile.ZipFile(path, "w") as z:
            for name, data in items:
                method = zipfile.ZIP_DEFLATED if name.endswith(".py") and len(data) > 1000 else zipfile.ZIP_STORED
                z.writestr(zipfile.ZipInfo(name, (1980, 1, 1, 0, 0, 0)), data, compress_type=method)

    write(f"{out}/model-like.pt", kept)
    code = [(n, b + b"  def forward(self, x):\n    return x\n" if n.endswith("code/__torch__.py") else b)
            for n, b in kept]
    write(f"{out}/foreign-code.pt", code)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
