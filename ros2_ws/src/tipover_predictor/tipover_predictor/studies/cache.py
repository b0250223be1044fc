"""On-disk cache of evaluated cases, keyed by the case's parameters and the code version.

The *code version* (:func:`~tipover_predictor.studies.cases.code_version`) is a hash of every
source and data file of ``tipover_core`` and of the study modules that compute a case's numbers
(:mod:`~tipover_predictor.studies.cases`, :mod:`~tipover_predictor.studies.metrics`): editing
the physics or the measures invalidates every cached result, editing the report's layout or
figures does not.

One file per case, ``<key>.npz`` (numpy arrays and a JSON header, loaded without pickle),
written atomically (temporary file, then rename), so an interrupted sweep resumes from the
cases it finished and a half-written file is never read.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from tipover_predictor.studies.cases import Case, code_version


def default_cache_dir() -> Path:
    """``$TIPOVER_CACHE_DIR``, else ``$XDG_CACHE_HOME/tipover/studies`` (``~/.cache/...``)."""
    if "TIPOVER_CACHE_DIR" in os.environ:
        return Path(os.environ["TIPOVER_CACHE_DIR"])
    root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return root / "tipover" / "studies"


def case_key(case: Case, version: str) -> str:
    """Cache key of ``case`` under code ``version`` (hex)."""
    text = json.dumps({"case": case.identity(), "code": version}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


class ResultCache:
    """Evaluated cases in a directory (created on first write).

    Args:
        root: the cache directory.
        version: code version the entries must match (default :func:`code_version`).
    """

    def __init__(self, root: str | Path, version: str | None = None) -> None:
        """Open (lazily) the cache at ``root`` for code ``version``."""
        self.root = Path(root)
        self.version = version or code_version()

    def path(self, case: Case, version: str | None = None) -> Path:
        """File holding ``case``'s result under code ``version`` (default: the cache's)."""
        return self.root / f"{case_key(case, version or self.version)}.npz"

    def get(self, case: Case) -> dict[str, Any] | None:
        """The stored result of ``case``, or ``None``."""
        path = self.path(case)
        if not path.is_file():
            return None
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            series = {name: data[f"series/{name}"] for name in header["series"]}
        return {
            "scalars": header["scalars"],
            "series": series,
            "code_version": header["code_version"],
        }

    def put(self, case: Case, result: dict[str, Any]) -> None:
        """Store ``result`` of ``case`` under the code version that computed it."""
        self.root.mkdir(parents=True, exist_ok=True)
        header = {
            "case": case.identity(),
            "scalars": result["scalars"],
            "series": sorted(result["series"]),
            "code_version": result["code_version"],
        }
        arrays = {f"series/{k}": np.asarray(v) for k, v in result["series"].items()}
        fd, tmp = tempfile.mkstemp(dir=self.root, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, header=np.array(json.dumps(header)), **arrays)
            os.replace(tmp, self.path(case, result["code_version"]))
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
