"""Lines of snapshot code in a Rust source tree: the snapshot module's files whole, plus, in the
other files, every function named save/load/save_state/load_state/snapshot/from_snapshot/restore/
mismatch and every type (and impl) named ``*Snapshot`` or ``*Snapshots``, each with its doc
comment and attributes.

    python3 scripts/reliability/snapshot_loc.py src
    git archive 32174e4 src | tar -x -C /tmp/old && python3 scripts/reliability/snapshot_loc.py /tmp/old/src
"""

from __future__ import annotations

import pathlib
import re
import sys

FUNCTION = re.compile(
    r"\s*(pub(\([a-z]+\))? )?fn (save|load|save_state|load_state|snapshot|from_snapshot|restore|mismatch)\b"
)
TYPE = re.compile(r"\s*(pub(\([a-z]+\))? )?(struct|enum) \w+Snapshots?\b|impl\b.*\b\w+Snapshots?\b.*\{$")


def item_lines(lines: list[str]) -> int:
    """Lines of the matching items in one file."""
    i, total = 0, 0
    while i < len(lines):
        if not (FUNCTION.match(lines[i]) or TYPE.match(lines[i])):
            i += 1
            continue
        start = i - 1
        while start >= 0 and lines[start].strip().startswith(("///", "#[")):
            start -= 1
        depth, end, opened = 0, i, False
        while end < len(lines):
            depth += lines[end].count("{") - lines[end].count("}")
            opened = opened or "{" in lines[end]
            if (opened and depth <= 0) or (not opened and lines[end].rstrip().endswith(";")):
                break
            end += 1
        total += end - start
        i = end + 1
    return total


def main(argv: list[str]) -> int:
    root = pathlib.Path(argv[1] if len(argv) > 1 else "src")
    module = other = 0
    for path in sorted(root.rglob("*.rs")):
        rel = path.relative_to(root)
        lines = path.read_text().splitlines()
        if rel.parts[0].startswith("snapshot"):
            print(f"{len(lines):5d} {rel} (whole file)")
            module += len(lines)
            continue
        n = item_lines(lines)
        if n:
            print(f"{n:5d} {rel}")
        other += n
    print(f"{module:5d} snapshot module + {other:5d} in the components = {module + other:5d} lines")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
