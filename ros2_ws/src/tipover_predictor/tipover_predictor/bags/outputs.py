"""Where ``tipover evaluate`` writes its outputs, and making way for them safely.

Shared by the command line (one bag) and the fleet run (many bags): outputs go beside the bag,
never through a symlink, and replace an existing output only with ``--force``.
"""

from __future__ import annotations

from pathlib import Path

from tipover_predictor.bags.errors import BagError


def bag_outputs(bag: Path) -> Path:
    """The default output bag ``<bag>_evaluated`` beside the bag (``.`` is the folder's name).

    Raises:
        BagError: the path has no name to derive one from (``/``).
    """
    src = bag.resolve() if bag.name in ("", ".", "..") else bag
    if src.is_file():  # one file of a bag: beside the bag, else beside the file
        src = src.parent if (src.parent / "metadata.yaml").is_file() else src.with_suffix("")
    if not src.name:
        raise BagError(bag, "has no name to name the outputs after; give -o/--csv or --no-output")
    return src.with_name(src.name + "_evaluated")


def _is_bag_dir(path: Path) -> bool:
    return path.is_dir() and all(
        p.is_file() and not p.is_symlink() and (p.name == "metadata.yaml" or p.suffix == ".mcap")
        for p in path.iterdir()
    )


def clear_output(path: Path, kind: str, force: bool) -> None:
    """Make way for an output: refuse a symlink always, an existing one without ``force``.

    A symlink would send the output elsewhere than the path printed; with ``force`` an
    existing CSV file or output bag (a folder of ``metadata.yaml`` and ``.mcap`` files only)
    is removed, anything else is refused.

    Raises:
        BagError: the output path is a symlink, exists without ``force``, or is not replaceable.
    """
    if path.is_symlink():
        raise BagError(path, f"is a symlink; the {kind} is not written through it")
    if not path.exists():
        return
    if not force:
        raise BagError(path, f"exists already; --force replaces the {kind}")
    if kind == "CSV" and path.is_file():
        path.unlink()
    elif kind == "output bag" and _is_bag_dir(path):
        for p in path.iterdir():
            p.unlink()
        path.rmdir()
    else:
        raise BagError(path, f"exists and is not a {kind}; it is not replaced")
