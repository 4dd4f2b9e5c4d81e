"""Provenance: what produced the report -- versions, git revision, every run's config."""
from __future__ import annotations

import platform
import sys
from importlib import metadata

from pipeline.report.stamp import git as _git
from pipeline.setup.config import data_dir
from pipeline.store.keys import code_version

#: where the project's measured timings live (``make bench`` writes them); the provenance page links it, the
#: report itself measures and shows none. An installed wheel carries docs/ as package data
PERF_DOC = data_dir("docs") / "performance.md"

#: packages whose versions the report states (the pinned stack and what draws the figures)
PACKAGES = ("pendulum-repro", "numpy", "scipy", "control", "pandas", "matplotlib", "pillow", "hydra-core", "omegaconf", "Jinja2",
            "joblib", "tabulate", "pytest", "pytest-mpl")


def environment() -> dict:
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    status = _git("status", "--porcelain", "--untracked-files=no")
    return {
        "python": sys.version.split()[0], "platform": platform.platform(),
        "git_revision": _git("rev-parse", "HEAD") or "unknown (not a git checkout)",
        "git_branch": _git("rev-parse", "--abbrev-ref", "HEAD") or "unknown",
        "git_dirty": bool(status) if status is not None else None,
        "code_version": code_version(), "packages": versions,
    }


def noise_seeds(config: dict) -> dict[str, int]:
    return {state: spec["seed"] for state, spec in ((config.get("signals") or {}).get("noise") or {}).items()
            if spec}


def run_rows(results) -> list[dict]:
    """One row per run of the report, in the order they were requested."""
    rows = []
    for res in results:
        cfg = res.config or {}
        rows.append({"label": res.run.label, "command": res.run.command, "overrides": list(res.run.overrides),
                     "config_hash": res.config_hash, "cache_key": res.key, "cached": res.cached,
                     "seconds": res.seconds, "outcome": res.outcome, "error": res.error,
                     "seeds": noise_seeds(cfg), "scenario": (cfg.get("scenario") or {}).get("name")})
    return rows
