"""The mode graph as a layered left-to-right diagram (the paper's Fig. 10), drawn as SVG.

Parallel edges between the same two modes share one arrow labelled with all their ids
(``g5, g6, g8``); self-loops are drawn as loops above their mode with their ids. The
layout is Graphviz ``dot`` when the ``dot`` program is installed, else a built-in
Sugiyama-style layered layout on networkx: cycles broken by reversing the arrows that point
backward in the declaration order (initial mode first, each mode sifted to where it
reverses the fewest), longest-path layers, dummy nodes on long edges, barycentre ordering
to reduce crossings. Graphviz is given the same orientation (``dir=back``). Both give a
:class:`GraphLayout` that :func:`mode_graph_svg` draws.
Every text is escaped, and the same model always gives the same SVG.

Example
-------
>>> from hybrid.registry import load_model
>>> lay = layout_modes(load_model("thermostat"), engine="layered")
>>> [(n.id, n.rank) for n in lay.nodes], [e.ids for e in lay.edges]
([('off', 0), ('on', 1)], [('turn_on',), ('turn_off',)])
>>> svg = mode_graph_svg(load_model("bouncing_ball"))
>>> svg.startswith("<svg") and ">bounce</text>" in svg
True
"""
from __future__ import annotations

import json
import logging
import math
import shutil
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from html import escape

import networkx as nx

from hybrid.automaton import HybridAutomaton
from hybrid.errors import OptionError

__all__ = ["NodeBox", "EdgeRoute", "GraphLayout", "layout_modes", "mode_graph_svg",
           "grouped_edges", "ENGINES"]

log = logging.getLogger(__name__)

ENGINES = ("auto", "dot", "layered")
"""Layout engines: ``dot`` (Graphviz), ``layered`` (built in), ``auto`` (dot if installed)."""

Point = tuple[float, float]

_CHAR = 7.0          # approximate width of one character of the node font, px
_NODE_H = 40.0       # height of a node box with a label line
_RANK_GAP = 86.0     # horizontal gap between layers
_ROW = 78.0          # vertical distance between rows
_LOOP = 30.0         # height of a self-loop above its node
_MARGIN = 24.0


@dataclass(frozen=True)
class NodeBox:
    """A mode drawn as a box centred at ``(x, y)``; ``rank`` is its layer (column)."""

    id: str
    label: str
    x: float
    y: float
    width: float
    height: float
    rank: int
    terminal: bool = False
    initial: bool = False


@dataclass(frozen=True)
class EdgeRoute:
    """The arrow of the edges ``ids`` from ``source`` to ``target`` through ``points``.

    ``points`` runs from the source box's border to the target's. With ``curve="through"``
    the arrow is a smooth curve through them; with ``curve="bezier"`` they are the control
    points of cubic Bézier pieces (``1 + 3k`` points: a self-loop, a Graphviz spline).
    """

    ids: tuple[str, ...]
    source: str
    target: str
    points: tuple[Point, ...]
    label_at: Point
    """The centre of the label."""
    curve: str = "through"

    @property
    def is_self_loop(self) -> bool:
        return self.source == self.target


@dataclass(frozen=True)
class GraphLayout:
    """Positions of the modes and routes of the edges, in pixels (y downwards)."""

    nodes: tuple[NodeBox, ...]
    edges: tuple[EdgeRoute, ...]
    width: float
    height: float
    engine: str

    def node(self, mode_id: str) -> NodeBox:
        """The box of ``mode_id``."""
        for n in self.nodes:
            if n.id == mode_id:
                return n
        raise KeyError(mode_id)


def grouped_edges(H: HybridAutomaton) -> dict[tuple[str, str], tuple[str, ...]]:
    """``(source, target) -> edge ids`` in declaration order, one entry per arrow.

    Example
    -------
    >>> from hybrid.registry import load_model
    >>> grouped_edges(load_model("bouncing_ball"))
    {('fall', 'fall'): ('bounce',)}
    """
    out: dict[tuple[str, str], list[str]] = {}
    for e in H.edges:
        out.setdefault((e.source, e.target), []).append(e.id)
    return {k: tuple(v) for k, v in out.items()}


def _label_lines(ids: Sequence[str], width: int = 16) -> list[str]:
    """Edge ids joined by commas, wrapped to lines of about ``width`` characters."""
    lines, line = [], ""
    for i, name in enumerate(ids):
        piece = name + ("," if i < len(ids) - 1 else "")
        if line and len(line) + 1 + len(piece) > width:
            lines.append(line)
            line = piece
        else:
            line = f"{line} {piece}" if line else piece
    return lines + ([line] if line else [])


def _box_size(mode_id: str, label: str) -> tuple[float, float]:
    lines = [mode_id] + ([label] if label != mode_id else [])
    width = max(52.0, _CHAR * max(len(t) for t in lines) + 18.0)
    return width, (_NODE_H if len(lines) > 1 else 28.0)


# -- the built-in layered layout ---------------------------------------------------------
def _linear_order(H: HybridAutomaton, pairs) -> list[str]:
    """Modes in an order with few backward arrows: declaration order (initial mode first),
    improved by sifting each mode to the position that reverses the fewest arrows."""
    order = [m.id for m in H.modes]
    if H.initial_mode in order:
        order.remove(H.initial_mode)
        order.insert(0, H.initial_mode)
    arrows = [(s, t) for s, t in pairs if s != t]

    def backward(seq) -> int:
        pos = {n: k for k, n in enumerate(seq)}
        return sum(1 for s, t in arrows if pos[s] > pos[t])

    improved = True
    while improved:
        improved = False
        for node in list(order[1:]):
            rest = [n for n in order if n != node]
            best, best_seq = backward(order), order
            for k in range(1, len(rest) + 1):
                seq = rest[:k] + [node] + rest[k:]
                score = backward(seq)
                if score < best:
                    best, best_seq = score, seq
            if best_seq is not order:
                order, improved = best_seq, True
    return order


def _acyclic(H: HybridAutomaton, pairs) -> nx.DiGraph:
    """The arrows as a DAG: those pointing backward in :func:`_linear_order` reversed."""
    order = _linear_order(H, pairs)
    pos = {n: k for k, n in enumerate(order)}
    dag = nx.DiGraph()
    dag.add_nodes_from(order)
    for s, t in pairs:
        if s != t:
            dag.add_edge(*((t, s) if pos[s] > pos[t] else (s, t)))
    return dag


def _ranks(dag: nx.DiGraph, order: Sequence[str]) -> dict[str, int]:
    rank = {}
    for node in nx.lexicographical_topological_sort(dag, key=order.index):
        rank[node] = max((rank[p] + 1 for p in dag.predecessors(node)), default=0)
    return rank


def _crossings(layers, edges_between) -> int:
    total = 0
    for i in range(len(layers) - 1):
        pos = {n: k for k, n in enumerate(layers[i + 1])}
        pairs = sorted((k, pos[b]) for k, a in enumerate(layers[i]) for b in edges_between[a])
        for x in range(len(pairs)):
            for y in range(x + 1, len(pairs)):
                if pairs[x][0] < pairs[y][0] and pairs[x][1] > pairs[y][1]:
                    total += 1
    return total


def _order_layers(layers: list[list[str]], up: dict, down: dict, sweeps: int = 12):
    """Barycentre ordering, alternating downward and upward sweeps; the best one kept."""
    best = [list(l) for l in layers]
    best_cross = _crossings(best, down)
    for sweep in range(sweeps):
        rng = range(1, len(layers)) if sweep % 2 == 0 else range(len(layers) - 2, -1, -1)
        nbrs = up if sweep % 2 == 0 else down
        for i in rng:
            ref = layers[i - 1] if sweep % 2 == 0 else layers[i + 1]
            pos = {n: k for k, n in enumerate(ref)}

            def key(item, pos=pos):
                k, n = item
                ns = [pos[m] for m in nbrs[n] if m in pos]
                return (sum(ns) / len(ns) if ns else k, k)
            layers[i] = [n for _, n in sorted(enumerate(layers[i]), key=key)]
        cross = _crossings(layers, down)
        if cross < best_cross:
            best, best_cross = [list(l) for l in layers], cross
    return best


def _layered(H: HybridAutomaton) -> GraphLayout:
    pairs = list(grouped_edges(H))
    order = [m.id for m in H.modes]
    dag = _acyclic(H, pairs)
    rank = _ranks(dag, order)
    chains: dict[tuple[str, str], list[str]] = {}
    up: dict[str, list[str]] = {n: [] for n in order}
    down: dict[str, list[str]] = {n: [] for n in order}
    for s, t in pairs:
        if s == t:
            continue
        u, v = (s, t) if dag.has_edge(s, t) else (t, s)
        chain = [u] + [f"\0{s}\0{t}\0{k}" for k in range(rank[u] + 1, rank[v])] + [v]
        for n, k in zip(chain[1:-1], range(rank[u] + 1, rank[v])):
            rank[n] = k
            up[n], down[n] = [], []
        for a, b in zip(chain, chain[1:]):
            down[a].append(b)
            up[b].append(a)
        chains[(s, t)] = chain if (u, v) == (s, t) else chain[::-1]
    layers = [[] for _ in range(max(rank.values(), default=0) + 1)]
    for n in order + sorted(n for n in rank if n not in set(order)):
        layers[rank[n]].append(n)
    layers = _order_layers(layers, up, down)
    return _place(H, pairs, layers, rank, chains, up, down)


def _y_positions(layers, sizes, up, down) -> dict[str, float]:
    """Rows: each node at the mean height of its neighbours, kept apart and in order."""
    y = {n: k * _ROW for layer in layers for k, n in enumerate(layer)}
    for it in range(8):
        seq = layers if it % 2 == 0 else layers[::-1]
        for layer in seq:
            want = []
            for n in layer:
                ns = [y[m] for m in up[n] + down[n]]
                want.append(sum(ns) / len(ns) if ns else y[n])
            for k, n in enumerate(layer):
                gap = (_ROW if not n.startswith("\0") else _ROW / 2.6)
                low = y[layer[k - 1]] + gap if k else -math.inf
                y[n] = max(want[k], low)
            for k in range(len(layer) - 2, -1, -1):  # pull back up where we overshot
                n, nxt = layer[k], layer[k + 1]
                gap = (_ROW if not n.startswith("\0") else _ROW / 2.6)
                y[n] = min(y[n], y[nxt] - gap) if y[nxt] - y[n] < gap else y[n]
    top = min(y.values(), default=0.0)
    return {n: v - top for n, v in y.items()}


def _place(H, pairs, layers, rank, chains, up, down) -> GraphLayout:
    sizes = {m.id: _box_size(m.id, m.label) for m in H.modes}
    col_w = [max((sizes[n][0] for n in layer if n in sizes), default=20.0) for layer in layers]
    x_of, x = [], _MARGIN + 30.0
    for w in col_w:
        x_of.append(x + w / 2)
        x += w + _RANK_GAP
    y = _y_positions(layers, sizes, up, down)
    loops = {s for s, t in pairs if s == t}
    dy = _MARGIN + _LOOP + 28.0 if loops else _MARGIN + 12.0
    pos = {n: (x_of[rank[n]], y[n] + dy) for n in rank}
    nodes = tuple(NodeBox(m.id, m.label, *pos[m.id], *sizes[m.id], rank[m.id], m.terminal,
                          m.id == H.initial_mode) for m in H.modes)
    boxes = {n.id: n for n in nodes}
    pair_set = set(pairs)
    edges = []
    for (s, t), ids in grouped_edges(H).items():
        if s == t:
            edges.append(_self_loop(boxes[s], ids))
            continue
        chain = chains[(s, t)]
        mids = [pos[n] for n in chain[1:-1]]
        edges.append(_route(boxes[s], boxes[t], mids, ids, (t, s) in pair_set))
    width = x - _RANK_GAP + _MARGIN
    height = max((v for _, v in pos.values()), default=0.0) + _NODE_H / 2 + _MARGIN
    return GraphLayout(nodes, tuple(edges), width, height, "layered")


def _border(box: NodeBox, toward: Point) -> Point:
    """Where the segment from the centre of ``box`` toward ``toward`` leaves the box."""
    dx, dy = toward[0] - box.x, toward[1] - box.y
    if dx == 0 and dy == 0:
        return box.x, box.y
    sx = (box.width / 2) / abs(dx) if dx else math.inf
    sy = (box.height / 2) / abs(dy) if dy else math.inf
    s = min(sx, sy)
    return box.x + dx * s, box.y + dy * s


def _route(a: NodeBox, b: NodeBox, mids: list[Point], ids, both_ways: bool) -> EdgeRoute:
    if not mids and both_ways:  # two opposite arrows between neighbours: bend each aside
        mx, my = (a.x + b.x) / 2, (a.y + b.y) / 2
        length = math.hypot(b.x - a.x, b.y - a.y) or 1.0
        nx_, ny_ = -(b.y - a.y) / length, (b.x - a.x) / length
        mids = [(mx + 14 * nx_, my + 14 * ny_)]
    first = mids[0] if mids else (b.x, b.y)
    last = mids[-1] if mids else (a.x, a.y)
    points = (_border(a, first), *mids, _border(b, last))
    return EdgeRoute(tuple(ids), a.id, b.id, points, _midpoint(points))


def _self_loop(box: NodeBox, ids) -> EdgeRoute:
    top = box.y - box.height / 2
    half = min(box.width / 2 - 6, 16.0)
    p0, p3 = (box.x - half, top), (box.x + half, top)
    p1, p2 = (box.x - half - 14, top - _LOOP - 8), (box.x + half + 14, top - _LOOP - 8)
    label_y = top - 0.75 * (_LOOP + 8) - 9 - 6 * (len(_label_lines(ids)) - 1)
    return EdgeRoute(tuple(ids), box.id, box.id, (p0, p1, p2, p3), (box.x, label_y), "bezier")


def _midpoint(points: Sequence[Point]) -> Point:
    lengths = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(points, points[1:])]
    half = sum(lengths) / 2
    for (a, b), length in zip(zip(points, points[1:]), lengths):
        if half <= length and length > 0:
            f = half / length
            return a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])
        half -= length
    return points[-1]


# -- Graphviz ----------------------------------------------------------------------------
def _dot_source(H: HybridAutomaton) -> str:
    """DOT of the arrows; those backward in :func:`_linear_order` written reversed with
    ``dir=back``, so that dot ranks the modes as the built-in layout does."""
    def q(text: str) -> str:
        return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
    pairs = grouped_edges(H)
    pos = {n: k for k, n in enumerate(_linear_order(H, list(pairs)))}
    lines = [f"digraph {q(H.name)} {{", "rankdir=LR; nodesep=0.3; ranksep=0.7;",
             'node [shape=box, fontname="Helvetica", fontsize=11];',
             'edge [fontname="Helvetica", fontsize=10];']
    for m in H.modes:
        w, h = _box_size(m.id, m.label)
        lines.append(f"{q(m.id)} [label={q(m.id)}, width={w / 72:.3f}, height={h / 72:.3f}, "
                     "fixedsize=true];")
    for k, ((s, t), ids) in enumerate(pairs.items()):
        label = q("\\n".join(_label_lines(ids)))
        if s != t and pos[s] > pos[t]:
            lines.append(f'{q(t)} -> {q(s)} [dir=back, hid="{k}", label={label}];')
        else:
            lines.append(f'{q(s)} -> {q(t)} [hid="{k}", label={label}];')
    return "\n".join(lines + ["}"]) + "\n"


def _dot(H: HybridAutomaton, program: str) -> GraphLayout:
    try:
        out = subprocess.run([program, "-Tjson"], input=_dot_source(H), text=True,
                             capture_output=True, timeout=60, check=True).stdout
        return _from_json(H, json.loads(out))
    except (OSError, subprocess.SubprocessError, ValueError, KeyError, IndexError) as exc:
        raise OptionError(f"graphviz '{program}' failed on model '{H.name}': {exc}") from None


def _spline(pos: str) -> tuple[list[tuple[float, float]], bool]:
    """Control points of a dot ``pos`` attribute with the arrow tip as the last point."""
    tip, at_start, pts = None, False, []
    for item in pos.split():
        parts = item.split(",")
        if parts[0] in ("e", "s"):
            tip, at_start = (float(parts[1]), float(parts[2])), parts[0] == "s"
        else:
            pts.append((float(parts[0]), float(parts[1])))
    if tip is not None:
        if at_start:
            pts[0] = tip
        else:
            pts[-1] = tip
    return pts, at_start


def _from_json(H: HybridAutomaton, data: dict) -> GraphLayout:
    """The layout of ``dot -Tjson`` output (points, y upwards) in pixels, y downwards."""
    height = float(data["bb"].split(",")[3])
    left, top = _MARGIN + 30.0, _MARGIN

    def at(x: float, y: float) -> Point:
        return x + left, height - y + top

    objects = data["objects"]
    centres = {o["name"]: at(*map(float, o["pos"].split(","))) for o in objects}
    xs = sorted({round(c[0], 1) for c in centres.values()})
    nodes = tuple(NodeBox(m.id, m.label, *centres[m.id], *_box_size(m.id, m.label),
                          xs.index(round(centres[m.id][0], 1)), m.terminal,
                          m.id == H.initial_mode) for m in H.modes)
    pairs = list(grouped_edges(H).items())
    edges = []
    for e in sorted(data.get("edges", ()), key=lambda e: int(e["hid"])):
        (s, t), ids = pairs[int(e["hid"])]
        pts, reversed_ = _spline(e["pos"])
        pts = [at(*p) for p in (pts[::-1] if reversed_ else pts)]
        label = at(*map(float, e["lp"].split(","))) if "lp" in e else pts[len(pts) // 2]
        edges.append(EdgeRoute(ids, s, t, tuple(pts), label, "bezier"))
    width = float(data["bb"].split(",")[2]) + left + _MARGIN
    return GraphLayout(nodes, tuple(edges), width, height + top + _MARGIN, "dot")


def layout_modes(H: HybridAutomaton, *, engine: str = "auto") -> GraphLayout:
    """Lay out the mode graph of ``H`` left to right.

    Parameters
    ----------
    H : HybridAutomaton
    engine : {"auto", "dot", "layered"}
        ``dot`` needs Graphviz's ``dot`` program; ``auto`` uses it when installed.

    Raises
    ------
    OptionError
        For an unknown engine, or ``engine="dot"`` without Graphviz.
    """
    if engine not in ENGINES:
        raise OptionError(f"unknown graph layout engine {engine!r} (known: {', '.join(ENGINES)})")
    program = shutil.which("dot") if engine in ("auto", "dot") else None
    if engine == "dot" and program is None:
        raise OptionError("graph layout engine 'dot' needs Graphviz (apt-get install graphviz)")
    if program is not None:
        return _dot(H, program)
    return _layered(H)


# -- SVG ---------------------------------------------------------------------------------
def _path(points: Sequence[Point], curve: str) -> str:
    p = [f"{x:.1f},{y:.1f}" for x, y in points]
    if curve == "bezier":
        return f"M{p[0]} " + " ".join(f"C{p[i]} {p[i + 1]} {p[i + 2]}"
                                      for i in range(1, len(p) - 2, 3))
    if len(points) == 2:
        return f"M{p[0]} L{p[1]}"
    out = [f"M{p[0]}"]
    pts = [points[0], *points, points[-1]]
    for i in range(1, len(pts) - 2):  # Catmull-Rom through the points, as cubic Béziers
        p0, p1, p2, p3 = pts[i - 1], pts[i], pts[i + 1], pts[i + 2]
        c1 = (p1[0] + (p2[0] - p0[0]) / 6, p1[1] + (p2[1] - p0[1]) / 6)
        c2 = (p2[0] - (p3[0] - p1[0]) / 6, p2[1] - (p3[1] - p1[1]) / 6)
        out.append(f"C{c1[0]:.1f},{c1[1]:.1f} {c2[0]:.1f},{c2[1]:.1f} {p2[0]:.1f},{p2[1]:.1f}")
    return " ".join(out)


def _node_svg(n: NodeBox, prefix: str) -> list[str]:
    x0, y0 = n.x - n.width / 2, n.y - n.height / 2
    title = escape(f"mode {n.id}" + (f" ({n.label})" if n.label != n.id else "")
                   + (", terminal" if n.terminal else "") + (", initial" if n.initial else ""))
    out = [f'<g class="mode"><title>{title}</title>',
           f'<rect x="{x0:.1f}" y="{y0:.1f}" width="{n.width:.1f}" height="{n.height:.1f}" '
           f'rx="7" fill="#eef3fb" stroke="#2b4a7a" stroke-width="{2 if n.initial else 1.2}"/>']
    if n.terminal:
        out.append(f'<rect x="{x0 + 3:.1f}" y="{y0 + 3:.1f}" width="{n.width - 6:.1f}" '
                   f'height="{n.height - 6:.1f}" rx="5" fill="none" stroke="#2b4a7a"/>')
    if n.label != n.id:
        out.append(f'<text x="{n.x:.1f}" y="{n.y - 3:.1f}" text-anchor="middle" '
                   f'font-weight="bold">{escape(n.id)}</text>')
        out.append(f'<text x="{n.x:.1f}" y="{n.y + 12:.1f}" text-anchor="middle" '
                   f'fill="#444">{escape(n.label)}</text>')
    else:
        out.append(f'<text x="{n.x:.1f}" y="{n.y + 4:.1f}" text-anchor="middle" '
                   f'font-weight="bold">{escape(n.id)}</text>')
    if n.initial:
        sx = x0 - 26
        out.append(f'<circle cx="{sx:.1f}" cy="{n.y:.1f}" r="3.5" fill="#2b4a7a"/>')
        out.append(f'<path d="M{sx:.1f},{n.y:.1f} L{x0:.1f},{n.y:.1f}" stroke="#2b4a7a" '
                   f'fill="none" marker-end="url(#{prefix}arrow)"/>')
    out.append("</g>")
    return out


def _edge_svg(e: EdgeRoute, css: str, prefix: str) -> list[str]:
    title = escape(f"{', '.join(e.ids)}: {e.source} → {e.target}")
    lines = _label_lines(e.ids)
    lx, ly = e.label_at
    ly += 4 - (len(lines) - 1) * 6  # label_at is the centre of the text block
    unused = css == "unused"
    stroke = ' stroke="#aaa" stroke-dasharray="4 3"' if unused else ' stroke="#555"'
    out = [f'<g class="edge {escape(css)}"><title>{title}</title>',
           f'<path d="{_path(e.points, e.curve)}" fill="none"{stroke} stroke-width="1.2" '
           f'marker-end="url(#{prefix}{"arrow-unused" if unused else "arrow"})"/>']
    for k, text in enumerate(lines):
        out.append(f'<text x="{lx:.1f}" y="{ly + 12 * k:.1f}" text-anchor="middle" '
                   f'font-size="10.5" fill="{"#888" if unused else "#1a4d8f"}" '
                   'stroke="#fff" stroke-width="3" stroke-linejoin="round" '
                   f'paint-order="stroke">{escape(text)}</text>')
    out.append("</g>")
    return out


def mode_graph_svg(H: HybridAutomaton, *, layout: GraphLayout | None = None,
                   edge_classes: Mapping[str, str] | None = None, id_prefix: str = "mg-",
                   engine: str = "auto") -> str:
    """The mode graph of ``H`` as an SVG document (no XML declaration: inline-ready).

    Parameters
    ----------
    H : HybridAutomaton
    layout : GraphLayout, optional
        Default: :func:`layout_modes` with ``engine``.
    edge_classes : mapping of edge id to CSS class, optional
        Extra class of an arrow (the first of its ids that has one): ``"unused"`` draws
        it dashed and grey.
    id_prefix : str
        Prefix of the SVG ids, so that several inline SVGs can share one page. The SVG
        has no style sheet (presentation attributes only), so it cannot restyle a page.
    """
    lay = layout if layout is not None else layout_modes(H, engine=engine)
    classes = edge_classes or {}
    prefix = escape(id_prefix)
    body = []
    for e in lay.edges:
        css = next((classes[i] for i in e.ids if i in classes), "")
        body += _edge_svg(e, css, prefix)
    for n in lay.nodes:
        body += _node_svg(n, prefix)
    head = [f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {lay.width:.0f} '
            f'{lay.height:.0f}" width="{lay.width:.0f}" height="{lay.height:.0f}" '
            f'role="img" aria-label="{escape(f"mode graph of {H.name}")}">',
            f"<title>{escape(f'Mode graph of {H.name}')}</title>",
            '<g font-family="Helvetica,Arial,sans-serif" font-size="12">',
            "<defs>" + "".join(
                f'<marker id="{prefix}{name}" viewBox="0 0 10 10" refX="9" refY="5" '
                'markerWidth="7" markerHeight="7" orient="auto-start-reverse">'
                f'<path d="M0,0 L10,5 L0,10 z" fill="{colour}"/></marker>'
                for name, colour in (("arrow", "#555"), ("arrow-unused", "#aaa"))) + "</defs>"]
    return "\n".join(head + body + ["</g>", "</svg>"]) + "\n"
