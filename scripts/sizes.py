#!/usr/bin/env python3
"""Source files over 700 lines and functions over 120 lines, outside tests.

Counts the lines of each tracked Rust source file up to its `#[cfg(test)]` module, and of each
function from its `fn` line to the closing brace at the same indent; files under `tests/`,
`examples/` and `benches/` are left out. Prints what is over the limits and exits 0.

    python3 scripts/sizes.py [--file-limit 700] [--fn-limit 120]
"""
import argparse
import re
import subprocess


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--file-limit", type=int, default=700)
    parser.add_argument("--fn-limit", type=int, default=120)
    args = parser.parse_args()
    files = subprocess.check_output(["git", "ls-files", "*.rs"], text=True).split()
    skip = ("tests/", "examples/", "benches/")
    files = [f for f in files if not any(f.startswith(s) or "/" + s in f for s in skip)]
    long_files, long_fns = [], []
    for path in files:
        with open(path, encoding="utf-8") as handle:
            lines = handle.read().split("\n")
        end = next((i for i, l in enumerate(lines) if l.startswith("#[cfg(test)]")), len(lines))
        if end > args.file_limit:
            long_files.append((path, end))
        for i, line in enumerate(lines[:end]):
            m = re.match(r"^(\s*)(pub(\((crate|super)\))? )?fn ", line)
            if not m or line.rstrip().endswith(";"):
                continue
            indent = m.group(1)
            for j in range(i + 1, end):
                if lines[j] == indent + "}":
                    if j - i + 1 > args.fn_limit:
                        long_fns.append((path, i + 1, j - i + 1))
                    break
    print(f"{len(files)} source files; {len(long_files)} over {args.file_limit} lines, "
          f"{len(long_fns)} functions over {args.fn_limit} lines")
    for path, n in long_files:
        print(f"  file {path}: {n} lines")
    for path, line, n in long_fns:
        print(f"  fn {path}:{line}: {n} lines")


if __name__ == "__main__":
    main()
