"""``hybrid export MODEL --format json|spaceex|dot [-o FILE]``: write a model in another format.

``json`` is the toolkit's model file (docs/model-format.md), ``dot`` the mode graph for
Graphviz, ``spaceex`` a SpaceEx model (``FILE.xml``) and its configuration (``FILE.cfg``
beside it, or ``--out-cfg``), which import back into an equal automaton. Files are written
atomically: a failed export leaves no partial file. Without ``-o``, JSON and DOT go to
standard output.
"""
from __future__ import annotations

import sys
from pathlib import Path

from hybrid.dot import to_dot
from hybrid.model_json import dumps
from hybrid.spaceex import to_spaceex_files

from .common import (UsageError, add_init_argument, add_model_argument,
                     load, write_atomic)


def add_arguments(parser) -> None:
    add_model_argument(parser)
    parser.add_argument("--format", choices=("json", "spaceex", "dot"), required=True,
                        help="output format")
    parser.add_argument("-o", "--output", metavar="FILE", default=None,
                        help="file to write (spaceex: the .xml; needed for spaceex)")
    parser.add_argument("--out-cfg", metavar="FILE", default=None,
                        help="spaceex: where to write the configuration (default: FILE with "
                             "the suffix .cfg)")
    add_init_argument(parser)


def _outputs(args) -> list[tuple[Path, str]]:
    """(path, text) of every file to write, all computed before anything is written."""
    if args.format != "spaceex":
        if args.out_cfg is not None:
            raise UsageError("--out-cfg applies only to --format spaceex")
        H = load(args.model, init=args.init, cfg=args.cfg)
        text = dumps(H) if args.format == "json" else to_dot(H)
        return [(Path(args.output), text)] if args.output else [(None, text)]
    if args.output is None:
        raise UsageError("--format spaceex needs -o FILE.xml (it writes the model and its "
                         ".cfg)")
    xml_path = Path(args.output)
    cfg_path = Path(args.out_cfg) if args.out_cfg else xml_path.with_suffix(".cfg")
    if cfg_path.resolve() == xml_path.resolve():
        raise UsageError(f"{cfg_path}: the configuration would overwrite the model; give "
                         "--out-cfg")
    files = to_spaceex_files(load(args.model, init=args.init, cfg=args.cfg))
    return [(xml_path, files.xml), (cfg_path, files.cfg)]


def run(args) -> int:
    outputs = _outputs(args)
    for path, _ in outputs:
        if path is not None and path.is_dir():
            raise UsageError(f"{path}: is a directory")
        if path is not None and not (path.parent if str(path.parent) else Path(".")).is_dir():
            raise UsageError(f"{path}: directory {path.parent} does not exist")
    for path, text in outputs:
        if path is None:
            sys.stdout.write(text)
        else:
            write_atomic(path, text)
    written = [str(path) for path, _ in outputs if path is not None]
    if written:
        print(f"wrote {' and '.join(written)}", file=sys.stderr)
    return 0
