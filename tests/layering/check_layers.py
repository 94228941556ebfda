#!/usr/bin/env python3
"""Lists every #include that reaches above its file's layer; exits 1 when there is one.

    check_layers.py ROOT

The layers are the top CMakeLists.txt's ARMBENCH_LAYERS, lowest first (the list the build reads
too). A file of a layer's folder may include headers of its own layer and of the layers below it.
tests/<layer>/ sits just above <layer>: its files may include their layer and the layers below,
and the tests/<lower layer>/ helpers, never a higher layer. The other folders of the tree
(bench/, examples/, tests/fuzz/, tests/layering/) sit above every layer, and no layer includes
them. An include is named by its first folder: a layer's ("sim/simulation.h"), tests/<layer>/,
another top folder, or a folder inside a layer's (proto/armbench/ holds the .proto whose
generated headers are "armbench/v1/…"); anything else is a system or package header.
"""

import os
import re
import sys

SOURCE_SUFFIXES = (".h", ".hpp", ".cc", ".cpp", ".in")
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')
LAYERS = re.compile(r"^\s*set\(\s*ARMBENCH_LAYERS\s+([^)]*)\)", re.MULTILINE)
SKIPPED = {".git", "build", "build-sanitize", "out"}


def read_layers(root):
    with open(os.path.join(root, "CMakeLists.txt"), encoding="utf-8") as f:
        text = f.read()
    found = LAYERS.findall(text)
    if len(found) != 1:
        sys.exit(f"{root}/CMakeLists.txt: expected one set(ARMBENCH_LAYERS ...), found {len(found)}")
    return found[0].split()


class Ranks:
    """The rank of a file or include: 2·i for layer i, 2·i + 1 for tests/<layer i>/, 2·n on top."""

    def __init__(self, root, layers):
        self.layers = layers
        self.top = 2 * len(layers)
        self.rank = {layer: 2 * i for i, layer in enumerate(layers)}
        # Folders inside a layer's folder that headers are generated under (proto/armbench/).
        self.inner = {}
        for layer in layers:
            folder = os.path.join(root, layer)
            if os.path.isdir(folder):
                for entry in os.listdir(folder):
                    if os.path.isdir(os.path.join(folder, entry)) and entry not in self.rank:
                        self.inner.setdefault(entry, layer)
        self.top_folders = {e for e in os.listdir(root) if os.path.isdir(os.path.join(root, e))}

    def name(self, rank):
        if rank == self.top:
            return "the top (bench/, examples/, tests/fuzz/, …)"
        layer = self.layers[rank // 2]
        return f"tests/{layer}/" if rank % 2 else f"{layer}/"

    def of_file(self, path):
        """The rank of the file at `path` (relative to the root, with /)."""
        parts = path.split("/")
        if parts[0] in self.rank:
            return self.rank[parts[0]]
        if parts[0] == "tests" and len(parts) > 2 and parts[1] in self.rank:
            return self.rank[parts[1]] + 1
        return self.top

    def of_include(self, header):
        """The rank of an included header, or None for a system or package header."""
        parts = header.split("/")
        if len(parts) < 2:
            return None
        if parts[0] in self.rank:
            return self.rank[parts[0]]
        if parts[0] == "tests":
            return self.rank[parts[1]] + 1 if parts[1] in self.rank else self.top
        if parts[0] in self.inner:
            return self.rank[self.inner[parts[0]]]
        if parts[0] in self.top_folders:
            return self.top
        return None


def sources(root):
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d not in SKIPPED and not d.startswith("."))
        for name in sorted(files):
            if name.endswith(SOURCE_SUFFIXES):
                path = os.path.join(folder, name)
                yield os.path.relpath(path, root).replace(os.sep, "/"), path


def upward_includes(root):
    """(path, line, header, file's rank, header's rank) of every upward include, and the counts."""
    ranks = Ranks(root, read_layers(root))
    found, files, includes = [], 0, 0
    for rel, path in sources(root):
        own = ranks.of_file(rel)
        files += 1
        with open(path, encoding="utf-8", errors="replace") as f:
            for number, line in enumerate(f, start=1):
                match = INCLUDE.match(line)
                if not match:
                    continue
                rank = ranks.of_include(match.group(1))
                if rank is None:
                    continue
                includes += 1
                if rank > own:
                    found.append((rel, number, match.group(1), ranks.name(own), ranks.name(rank)))
    return ranks.layers, found, files, includes


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    layers, found, files, includes = upward_includes(argv[1])
    for rel, number, header, own, above in found:
        print(f'{rel}:{number}: #include "{header}": {own} includes {above}, above it')
    order = " → ".join(layers)
    if found:
        print(f"{len(found)} upward include(s) in {files} files; the layers, lowest first: {order}")
        return 1
    print(f"no upward include: {includes} includes of the tree's layers in {files} files ({order})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
