"""Model references: ``NAME[:VARIANT]``, a ``.py`` file with ``build()``, or a model file.

Built-in and third-party models are found the same way, through the ``hybrid.models``
entry-point group. An entry point names a module that defines ``build(variant=None)``
and, optionally, ``VARIANTS`` (the variant names, default first). A third-party package
declares its models in its own ``pyproject.toml``::

    [project.entry-points."hybrid.models"]
    my_gearbox = "my_package.gearbox"

Model files are read as data by the loader registered for their suffix (``.json``; other
formats add theirs to :data:`FILE_LOADERS`). A ``.py`` reference is Python code by
definition and is run like a script: only name ``.py`` files you trust.

Example
-------
>>> H = load_model("bouncing_ball")
>>> H.name
'bouncing_ball'
>>> "thermostat" in available_models()
True
"""
from __future__ import annotations

import ast
import importlib
import importlib.util
import inspect
import logging
import os
import stat
import sys
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from .errors import HybridError, ModelError, ModelNotFound
from .io import file_kind

if TYPE_CHECKING:  # pragma: no cover
    from .automaton import HybridAutomaton

__all__ = ["load_model", "available_models", "ModelInfo", "FILE_LOADERS", "GROUP"]

GROUP = "hybrid.models"
log = logging.getLogger(__name__)

FILE_LOADERS: dict[str, str] = {
    ".json": "hybrid.model_json:load",
    ".xml": "hybrid.spaceex:load",
}
"""Suffix -> ``"module:function"`` of the loader for model files of that format."""


@dataclass(frozen=True)
class ModelInfo:
    """What ``hybrid list`` shows of a registered model."""

    name: str
    module: str
    variants: tuple[str, ...]
    summary: str


def _registered() -> dict[str, str]:
    return {ep.name: ep.value for ep in entry_points(group=GROUP)}


def _import(target: str) -> ModuleType:
    try:
        return importlib.import_module(target.split(":")[0])
    except ImportError as exc:
        raise ModelNotFound(f"model module {target!r} cannot be imported: {exc}") from None
    except Exception as exc:  # noqa: BLE001 - any failure of a model module is the model's
        raise ModelError(f"model module {target!r} cannot be imported: "
                         f"{_describe(exc)}") from exc


def _describe(exc: BaseException) -> str:
    """One line for an exception raised by a model's own code."""
    if isinstance(exc, SyntaxError):
        return f"line {exc.lineno}: {exc.msg}"
    return f"{type(exc).__name__}: {exc}".splitlines()[0]


def available_models() -> dict[str, ModelInfo]:
    """Every model registered in the ``hybrid.models`` entry-point group, by name.

    A model's summary (the first line of its module's docstring) and variants are read
    from its source without running it, when the source says them plainly (a literal
    ``VARIANTS``) and every module it imports exists; otherwise the module is imported.
    A model that cannot be imported is listed as unusable rather than hiding the others.
    """
    out = {}
    for name, target in sorted(_registered().items()):
        try:
            variants, doc = _metadata(target)
        except HybridError as exc:  # one broken package must not hide the other models
            log.warning("model %r: %s", name, exc)
            out[name] = ModelInfo(name, target, (), f"(unusable: {exc})")
            continue
        lines = (doc or "").strip().splitlines()
        out[name] = ModelInfo(name, target, variants, lines[0] if lines else "")
    return out


def _metadata(target: str) -> tuple[tuple[str, ...], str | None]:
    """``(VARIANTS, docstring)`` of a model module: from its source when that says them
    (no code of it runs), else by importing it."""
    found = _static_metadata(target.split(":")[0])
    if found is not None:
        return found
    module = _import(target)
    return tuple(getattr(module, "VARIANTS", ("default",))), module.__doc__


def _static_metadata(module_name: str) -> tuple[tuple[str, ...], str | None] | None:
    try:
        spec = importlib.util.find_spec(module_name)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.origin or not spec.origin.endswith(".py"):
        return None
    try:
        tree = ast.parse(Path(spec.origin).read_text(encoding="utf-8"))
    except (OSError, SyntaxError, ValueError):
        return None
    variants: tuple[str, ...] = ("default",)
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "VARIANTS"
                                                for t in node.targets):
            try:
                variants = tuple(ast.literal_eval(node.value))
            except ValueError:
                return None
        missing = _missing_import(node, module_name, spec)
        if missing is not None:
            raise ModelNotFound(f"model module {module_name!r} cannot be imported: No module "
                                f"named {missing!r}")
    return variants, ast.get_docstring(tree)


def _missing_import(node: ast.stmt, module_name: str, spec) -> str | None:
    """The first module a top-level import statement names that does not exist."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
        names = [node.module]
    elif isinstance(node, ast.ImportFrom) and node.level > 0:
        # a module of the same package: looked for on disk (find_spec would run the
        # package's own __init__, the code this reading avoids)
        folder = Path(spec.origin).parent
        for _ in range(node.level - 1):
            folder = folder.parent
        if node.module is None:
            return None
        target = folder.joinpath(*node.module.split("."))
        if target.with_suffix(".py").is_file() or (target / "__init__.py").is_file():
            return None
        return node.module
    else:
        return None
    for name in names:
        try:
            if importlib.util.find_spec(name) is None:
                return name
        except (ImportError, ValueError):
            return name
    return None


def _build(module: ModuleType, variant: str | None, where: str) -> "HybridAutomaton":
    from .automaton import HybridAutomaton
    build: Callable | None = getattr(module, "build", None)
    if not callable(build):
        raise ModelNotFound(f"{where}: defines no build() function")
    variants = tuple(getattr(module, "VARIANTS", ("default",)))
    if variant is not None and variant not in variants:
        raise ModelNotFound(f"{where}: no variant {variant!r} (variants: {', '.join(variants)})")
    try:
        H = build(variant) if variant is not None else build()
    except HybridError:
        raise
    except Exception as exc:  # noqa: BLE001 - a bug in the model's code, named in one line
        raise ModelError(f"{where}: build() raised {_describe(exc)}") from exc
    if not isinstance(H, HybridAutomaton):
        raise ModelError(f"{where}: build() returned {type(H).__name__}, not a HybridAutomaton")
    return H


def _load_file(path: Path, variant: str | None, init: str | None = None,
               cfg: str | os.PathLike | None = None) -> "HybridAutomaton":
    suffix = path.suffix.lower()
    if not path.exists():
        raise ModelNotFound(f"{path}: no such file")
    if suffix == ".py":
        mode = path.stat().st_mode
        if not stat.S_ISREG(mode):
            raise ModelError(f"{path}: not a regular file ({file_kind(mode)})")
        spec = importlib.util.spec_from_file_location(f"_hybrid_model_{path.stem}", path)
        if spec is None or spec.loader is None:
            raise ModelNotFound(f"{path}: cannot be imported")
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        try:
            spec.loader.exec_module(module)
        except Exception as exc:  # noqa: BLE001 - the file's own code failed
            sys.modules.pop(spec.name, None)
            raise ModelError(f"{path}: cannot be imported: {_describe(exc)}") from exc
        return _build(module, variant, str(path))
    if suffix not in FILE_LOADERS:
        raise ModelNotFound(f"{path}: unknown model file type {suffix!r} "
                            f"(known: .py, {', '.join(FILE_LOADERS)})")
    if variant is not None:
        raise ModelNotFound(f"{path}: model files have no variants")
    module_name, func = FILE_LOADERS[suffix].split(":")
    loader = getattr(importlib.import_module(module_name), func)
    options = {k: v for k, v in (("init", init), ("cfg", cfg)) if v is not None}
    taken = inspect.signature(loader).parameters
    for key in options:
        if key not in taken:
            what = "initial-condition" if key == "init" else "configuration-file"
            raise ModelError(f"{path}: {suffix} model files take no {what} option")
    return loader(path, **options)


def load_model(reference: str, *, init: str | None = None,
               cfg: str | os.PathLike | None = None) -> "HybridAutomaton":
    """Resolve a model reference into an automaton.

    Parameters
    ----------
    reference : str
        ``NAME`` or ``NAME:VARIANT`` of a registered model, or a path to a ``.py`` file
        defining ``build()`` (optionally ``file.py:VARIANT``) or to a model file
        (``.json``, and the formats registered in :data:`FILE_LOADERS`). A file whose
        name contains ``:`` is found as it is: an existing file wins over the
        ``NAME:VARIANT`` reading. A ``.py`` file is run as Python code: only name files
        you trust.
    init : str, optional
        An initial condition for model files whose loader takes one (SpaceEx ``.xml``:
        the syntax of the ``.cfg``'s ``initially``); it replaces the file's own.
    cfg : path, optional
        The configuration file of a SpaceEx model (default: the ``.cfg`` beside it).

    Raises
    ------
    ModelNotFound
        The reference names no registered model, variant or existing file.
    ModelError
        The model file is unusable (the message names the file and the place).
    """
    if not isinstance(reference, str) or not reference:
        raise ModelNotFound("empty model reference")
    whole = Path(reference)
    if ":" in reference and (whole.exists() or whole.is_symlink()):
        base, variant = reference, None  # an existing file wins: "with:colon.json"
    else:
        base, _, variant = reference.partition(":")
        variant = variant or None
    path = Path(base)
    if path.suffix.lower() in {".py", *FILE_LOADERS} or "/" in base or path.is_file():
        if (init is not None or cfg is not None) and path.suffix.lower() == ".py":
            raise ModelError(f"{path}: .py models take no initial-condition or configuration "
                             "option")
        return _load_file(path, variant, init, cfg)
    if init is not None or cfg is not None:
        what = "an initial-condition" if init is not None else "a configuration-file"
        raise ModelError(f"model {base!r}: {what} option applies only to model files that "
                         "take one (SpaceEx .xml)")
    registered = _registered()
    if base not in registered:
        raise ModelNotFound(f"unknown model {base!r} (registered: "
                            f"{', '.join(sorted(registered)) or 'none'}; or give a file path)")
    return _build(_import(registered[base]), variant, f"model {base!r}")
