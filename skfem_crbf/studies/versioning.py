"""The code version that run caches are keyed by, so rebuilt pages never reuse results of older code."""
from __future__ import annotations

import hashlib
import json
import subprocess
from functools import lru_cache
from pathlib import Path


@lru_cache(maxsize=1)
def code_version() -> str:
    """``<package version>+g<commit>[.<hash of uncommitted package changes>]``.

    Without git (an installed wheel) it falls back to the package version
    plus a hash of the package's own source files, which changes with any
    edit as well.
    """
    __version__ = _package_version()
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], cwd=root, capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
        diff = subprocess.run(["git", "diff", "HEAD", "--", "."], cwd=root, capture_output=True,
                              timeout=10, check=True).stdout
        untracked = subprocess.run(["git", "ls-files", "--others", "--exclude-standard", "--", "."],
                                   cwd=root, capture_output=True, timeout=10, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return f"{__version__}+src.{_source_hash(root)}"
    if not head:
        return f"{__version__}+src.{_source_hash(root)}"
    dirty = diff or untracked
    if dirty:
        extra = hashlib.sha1(diff + b"".join(_read(root / f) for f in untracked.decode().split())).hexdigest()[:10]
        return f"{__version__}+g{head}.{extra}"
    return f"{__version__}+g{head}"


def _package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("skfem-crbf")
    except PackageNotFoundError:  # run from a source tree that is not installed
        return "0+unknown"


def _read(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError:
        return b""


def _source_hash(root: Path) -> str:
    h = hashlib.sha1()
    for f in sorted(root.rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def cached_json(path: Path, compute) -> dict:
    """The JSON object stored at ``path``, or ``compute()`` stored there first (atomically)."""
    path = Path(path)
    if path.exists():
        return json.loads(path.read_text())
    out = compute()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(out))
    tmp.replace(path)  # a half-written file never looks finished
    return out
