"""The one place that knows where things go: results, figures, executed notebooks, caches.

=========  ===============================  ===============================
mode       statistics, executed notebooks   figures
=========  ===============================  ===============================
``paper``  ``results/paper/``               ``figures/``
``ci``     ``results/ci/``                  ``results/ci/figures/``
=========  ===============================  ===============================

These are the folders of the paper's bodies.  The results of any other body go to its
own ``output`` folder (``folders(mode, output=...)``, named by ``run.outputs.output_of``
from the body): ``results/<output>/<mode>/`` and, in paper mode, ``figures/<output>/``
(``results/<output>/ci/figures/`` in CI mode).

Heavy intermediate data (sections, tables, ensembles, checkpoints) are cached under
``.cache/<mode>/`` (``folders(mode)["cache"]``) so plotting never reruns a simulation.
"""
from __future__ import annotations

import os
import re
from pathlib import Path

__all__ = ["MODES", "project_root", "check_mode", "check_output", "folders", "cache_folder",
           "relative"]


MODES = ("paper", "ci")


def project_root() -> Path:
    """The repository root: ``$HY51_ROOT``, else the first parent holding ``reference/``."""
    env = os.environ.get("HY51_ROOT")
    if env:
        return Path(env).resolve()
    here = Path.cwd().resolve()
    for d in (here, *here.parents):
        if (d / "reference" / "paper_values.yaml").exists():
            return d
    pkg = Path(__file__).resolve().parent.parent
    if (pkg / "reference" / "paper_values.yaml").exists():
        return pkg
    return here


def check_mode(mode):
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    return mode


def check_output(output):
    """``output`` if it names a body's own output folder (lower-case letters, digits,
    '.', '_', '-'; not a mode's name), or None; else ``ValueError``."""
    if output is None:
        return None
    if (not isinstance(output, str) or not re.fullmatch(r"[a-z0-9][a-z0-9._-]*", output)
            or output in MODES or output == "figures"):
        raise ValueError(f"output must be a folder name of lower-case letters, digits, '.', "
                         f"'_' and '-' (not {list(MODES)} or 'figures'), got {output!r}")
    return output


def folders(mode, root=None, output=None) -> dict:
    """Output folders of a mode: ``results``, ``figures``, ``notebooks``, ``cache``.

    Parameters
    ----------
    mode : {"paper", "ci"}
    root : path, optional
        The project root (``project_root()``).
    output : str, optional
        The output folder of a body that is not the paper's (``run.outputs.output_of``);
        None: the paper's bodies' folders.  The cache is shared (its keys hash the body).
    """
    check_mode(mode)
    output = check_output(output)
    root = Path(root) if root is not None else project_root()
    res = root / "results" / mode if output is None else root / "results" / output / mode
    fig = (root / "figures" if output is None else root / "figures" / output)
    d = {"results": res,
         "figures": fig if mode == "paper" else res / "figures",
         "notebooks": res / "notebooks",
         "cache": root / ".cache" / mode}
    for p in d.values():
        p.mkdir(parents=True, exist_ok=True)
    return d


def cache_folder(mode, name, root=None) -> Path:
    """The cache folder ``.cache/<mode>/<name>`` (created): tables, checkpoints, memoised data."""
    d = folders(mode, root)["cache"] / name
    d.mkdir(parents=True, exist_ok=True)
    return d


def checkpoint_folder(cache) -> Path:
    """Where the checkpointed batches (``run.ensemble.run_tasks``) of work memoised in the
    cache folder ``cache`` live: its ``checkpoints/`` subfolder (created when used)."""
    return Path(cache) / "checkpoints"


def relative(path, root=None) -> str:
    """``path`` relative to the project root when inside it (for printed messages:
    executed notebooks must hold no absolute paths of the machine they ran on)."""
    root = Path(root) if root is not None else project_root()
    p = Path(path)
    try:
        return str(p.resolve().relative_to(root.resolve()))
    except ValueError:
        return p.name
