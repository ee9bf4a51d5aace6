"""Where an example script writes: the committed docs/ only on the documented regeneration (the
default options), else the user's --out-dir or a directory under target/. Shared by
examples/building.py and examples/paper.py."""

from __future__ import annotations

import argparse
from pathlib import Path


def inside(path: Path, directory: Path) -> bool:
    p, d = Path(path).resolve(), Path(directory).resolve()
    return p == d or p.is_relative_to(d)


def output_dir(ap: argparse.ArgumentParser, args, *, docs: Path, default_out: Path,
               neutral: set[str], regeneration: str) -> Path:
    """docs/ for the default options (those in ``neutral`` do not count), else --out-dir or
    ``default_out``. The committed docs/ must only ever hold the default run (the README quotes
    it); a short or partial run there would silently replace it, so --out-dir or --json inside
    docs/ with other options is an argparse error."""
    changed = [f"--{k.replace('_', '-')}" for k, v in vars(args).items()
               if k not in neutral and v != ap.get_default(k)]
    for what, path in (("--out-dir", args.out_dir), ("--json", args.json)):
        if changed and path is not None and inside(path, docs):
            ap.error(f"{what} {path} is inside docs/, which holds the default run only (written by "
                     f"{regeneration}); with {', '.join(changed)} choose a directory outside docs/")
    if args.out_dir is not None:
        return args.out_dir
    if not changed:
        return docs
    print(f"non-default options ({', '.join(changed)}): writing to {default_out} (docs/ holds the default "
          f"run only, written by {regeneration}; --out-dir DIR to choose)")
    return default_out
