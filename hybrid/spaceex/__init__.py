"""SpaceEx XML import and export: models from and for SpaceEx, HyST, JuliaReach, CORA.

:func:`load` reads a SpaceEx model file (the ``sspaceex`` XML schema) and the
configuration beside it (same stem, ``.cfg``), flattens the network into one automaton and
returns a :class:`~hybrid.automaton.HybridAutomaton`; :func:`to_spaceex_files` writes one.
The XML is parsed with defusedxml (no document type declarations, entities or external
references), expression text goes through the restricted parser, and every construct the
toolkit cannot represent is refused with ``FILE:LINE: message``. The format, the name
mapping and the semantics (urgent and may-transitions) are described in docs/formats.md.

Example
-------
>>> from hybrid.registry import load_model
>>> H = load_model("thermostat")
>>> files = to_spaceex_files(H)
>>> loads(files.xml, cfg=files.cfg) == H
True
"""
from __future__ import annotations

import math
import os
import re
from pathlib import Path

from ..automaton import HybridAutomaton
from ..errors import ModelError
from ..io import read_bounded, read_text
from .cfg import MAX_CFG_BYTES, SpaceExConfig, parse_cfg
from .components import Component, read_components
from .errors import SpaceExError
from .flatten import flatten
from .initial import Initially
from .reader import MAY_POLICIES, build_automaton
from .writer import SYSTEM, SpaceExFiles, to_spaceex_files
from .xmltree import MAX_BYTES, parse_xml

__all__ = ["load", "loads", "to_spaceex_files", "SpaceExFiles", "SpaceExError",
           "SpaceExConfig", "parse_cfg", "MAY_POLICIES", "SYSTEM"]


def _system(components: dict[str, Component], cfg: SpaceExConfig | None,
            source: str) -> str:
    """The component to analyse: the configuration's ``system``, else the one not bound."""
    if cfg is not None and cfg.system:
        if cfg.system not in components:
            raise SpaceExError(f"system {cfg.system!r} is not a component of {source} "
                               f"(components: {', '.join(components)})", source=cfg.source,
                               line=cfg.settings["system"].line)
        return cfg.system
    bound = {b.component for c in components.values() for b in c.binds}
    roots = [cid for cid in components if cid not in bound]
    if len(roots) == 1:
        return roots[0]
    if SYSTEM in roots:
        return SYSTEM
    raise SpaceExError(f"cannot tell which component is the system ({', '.join(roots)}): "
                       "name it with system = \"...\" in the .cfg", source=source)


def loads(xml: str | bytes, *, cfg: str | None = None, init: str | None = None,
          source: str = "<string>", cfg_source: str = "<cfg>", name: str | None = None,
          may: str = "may") -> HybridAutomaton:
    """Build an automaton from SpaceEx model text and configuration text.

    Parameters
    ----------
    xml : str or bytes
        The SpaceEx model.
    cfg : str, optional
        The configuration (``system``, ``initially``).
    init : str, optional
        An initial condition in the syntax of ``initially``
        (``"loc(sys)==fall & h == 10 & v == 0"``); it replaces the configuration's.
    source, cfg_source : str
        File names for messages.
    name : str, optional
        Model name if the file's toolkit note gives none (default: ``source``'s stem).
    may : {"may", "urgent", "refuse"}
        Transitions without ``asap="true"``: import them as may-transitions (edges with
        ``urgent=False``, SpaceEx's meaning), as urgent edges (with a logged warning), or
        refuse them.

    Raises
    ------
    SpaceExError
        For unsafe or malformed XML and every construct the toolkit refuses, naming the
        file and the line.
    """
    data = xml.encode("utf-8") if isinstance(xml, str) else xml
    components = read_components(parse_xml(data, source=source), source=source)
    config = parse_cfg(cfg, source=cfg_source) if cfg is not None else None
    flat = flatten(components, _system(components, config, source), source=source)
    if init is not None:
        initially = Initially(init, source)
    elif config is not None and config.initially is not None:
        initially = Initially(config.initially.value, cfg_source, config.initially.line,
                              from_cfg=True)
    else:
        initially = None
    forbidden = None
    if config is not None and config.forbidden is not None \
            and config.forbidden.value.strip():  # forbidden = "": no forbidden state
        forbidden = Initially(config.forbidden.value, cfg_source, config.forbidden.line,
                              from_cfg=True)
    if name is None:
        name = re.sub(r"\W", "_", Path(source).stem) or "spaceex_model"
        name = name if name[0].isalpha() else f"m_{name}"
    return build_automaton(flat, source=source, name=name, initially=initially, may=may,
                           forbidden=forbidden, horizon=_horizon(config))


def _horizon(config) -> float | None:
    """The configuration's ``time-horizon`` as a number (None when absent); a value that
    is not a positive number is refused, naming its line."""
    if config is None or config.get("time-horizon") is None:
        return None
    setting = config.settings["time-horizon"]
    try:
        value = float(setting.value)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise SpaceExError(f"time-horizon {setting.value!r} is not a positive number",
                           source=config.source, line=setting.line)
    return value


def _read(reader, path: Path, limit: int, what: str):
    """A bounded read of a regular file; refusals as ``FILE: reason`` SpaceEx errors."""
    try:
        return reader(path, max_bytes=limit, what=what)
    except SpaceExError:
        raise
    except ModelError as exc:
        raise SpaceExError(str(exc).removeprefix(f"{path}: "), source=str(path)) from None


def load(path: str | os.PathLike, *, cfg: str | os.PathLike | None = None,
         init: str | None = None, may: str = "may") -> HybridAutomaton:
    """Load a SpaceEx model file and its configuration.

    Parameters
    ----------
    path : path
        The ``.xml`` model.
    cfg : path, optional
        The configuration; by default the file with the same stem and suffix ``.cfg``
        beside the model, if there is one.
    init : str, optional
        An initial condition that replaces the configuration's ``initially``.
    may : {"may", "urgent", "refuse"}
        See :func:`loads`.
    """
    path = Path(path)
    data = _read(read_bounded, path, MAX_BYTES, "SpaceEx model")
    cfg_path = Path(cfg) if cfg is not None else path.with_suffix(".cfg")
    cfg_text = None
    if cfg is not None or cfg_path.exists():
        cfg_text = _read(read_text, cfg_path, MAX_CFG_BYTES, "SpaceEx configuration")
    return loads(data, cfg=cfg_text, init=init, source=str(path), cfg_source=str(cfg_path),
                 may=may)
