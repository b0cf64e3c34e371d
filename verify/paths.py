"""Mode sequences as paths in the mode graph, bounded by depth and by cycle repeats.

Plain functions over the automaton's graph (``H.graph``: a networkx ``MultiDiGraph``
with modes as nodes, node attribute ``terminal``, edges keyed by edge id), the graph
always the first argument.

How self-loops and cycles enter the enumeration
-----------------------------------------------
A *path* is a tuple of edge ids of **transitions** (edges whose target differs from their
source). Self-loops (impacts that keep the mode) are not spelled out in a path: each visit
of a mode may fire up to a bounded number of its self-loops, in any order, before the
transition that leaves it; the bounded model checker (:mod:`verify.bmc`) decides which
self-loops fire, and a witness lists them. This keeps the number of paths independent of
how often a sleeve bounces, and a simulated run maps to exactly one path
(:func:`split_self_loops`).

Two bounds keep the enumeration finite:

* ``depth``: at most that many transitions;
* ``loops``: a path may re-enter a mode it has already visited at most ``loops`` times
  (per mode): ``loops=0`` gives paths through distinct modes, ``loops=1`` lets every cycle
  of the graph be run through once more, and so on.

Paths start at a given mode and end on entering a target mode (the terminal modes by
default); a run stops there, so a path never continues past a target.

Example
-------
>>> from hybrid.registry import load_model
>>> G = load_model("water_tank").graph
>>> transitions(G, "fill1"), self_loops(G, "fill1")
(('to_tank2',), ())
>>> list(mode_paths(G, "fill1", targets={"fill1"}, depth=4, loops=1))
[('to_tank2', 'to_tank1')]
>>> modes_of(G, "fill1", ("to_tank2", "to_tank1"))
('fill1', 'fill2', 'fill1')
"""
from __future__ import annotations

from collections.abc import Collection, Iterable, Iterator, Sequence
from functools import lru_cache

import networkx as nx

from hybrid.options import check_integer
from hybrid.errors import ModelError

__all__ = ["transitions", "self_loops", "terminal_modes", "mode_paths", "modes_of",
           "walk_error", "split_self_loops", "prefix_tree"]


@lru_cache(maxsize=32)
def _index(G: nx.MultiDiGraph) -> dict[str, tuple[str, str]]:
    """Edge id -> (source, target), in the graph's order."""
    return {k: (u, v) for u, v, k in G.edges(keys=True)}


@lru_cache(maxsize=32)
def _out(G: nx.MultiDiGraph) -> dict[str, tuple[tuple[str, ...], tuple[str, ...]]]:
    """Mode -> (transition edge ids, self-loop edge ids), each in the graph's order."""
    out: dict[str, tuple[list[str], list[str]]] = {n: ([], []) for n in G.nodes}
    for u, v, k in G.edges(keys=True):
        out[u][1 if u == v else 0].append(k)
    return {n: (tuple(a), tuple(b)) for n, (a, b) in out.items()}


def _mode(G: nx.MultiDiGraph, mode: str) -> str:
    if mode not in G:
        raise ModelError(f"no mode {mode!r} in the graph (modes: {', '.join(G.nodes)})")
    return mode


def transitions(G: nx.MultiDiGraph, mode: str) -> tuple[str, ...]:
    """Ids of the edges leaving ``mode`` for another mode.

    Raises
    ------
    ModelError
        When ``mode`` is not a node of ``G``.
    """
    return _out(G)[_mode(G, mode)][0]


def self_loops(G: nx.MultiDiGraph, mode: str) -> tuple[str, ...]:
    """Ids of the self-loops of ``mode`` (edges that keep the mode)."""
    return _out(G)[_mode(G, mode)][1]


def terminal_modes(G: nx.MultiDiGraph) -> frozenset[str]:
    """The modes whose node attribute ``terminal`` is true.

    Example
    -------
    >>> from hybrid.registry import load_model
    >>> sorted(terminal_modes(load_model("amt_synchronizer").graph))
    ['S15']
    """
    return frozenset(n for n, data in G.nodes(data=True) if data.get("terminal"))


def _check_bounds(depth: int, loops: int) -> None:
    for name, value in (("depth", depth), ("loops", loops)):
        check_integer(name, value, error=ModelError)


def mode_paths(G: nx.MultiDiGraph, source: str, *, depth: int, loops: int,
               targets: Collection[str] | None = None) -> Iterator[tuple[str, ...]]:
    """Paths of transitions from ``source`` to a target mode, depth first.

    Parameters
    ----------
    G : networkx.MultiDiGraph
        The mode graph (``H.graph``).
    source : str
        The mode paths start in (``H.initial_mode``).
    depth : int
        Most transitions in a path.
    loops : int
        Most re-entries of any one mode in a path (cycle repeats).
    targets : collection of str, optional
        Modes where paths end; the terminal modes by default. A path ends on entering
        one; ``source`` itself counts only when re-entered.

    Yields
    ------
    tuple of str
        Edge ids, in the graph's edge order at each branching (deterministic).

    Raises
    ------
    ModelError
        For an unknown mode or a negative bound.

    Example
    -------
    >>> from hybrid.registry import load_model
    >>> G = load_model("amt_synchronizer").graph
    >>> p = next(mode_paths(G, "S1", depth=12, loops=0))
    >>> modes_of(G, "S1", p)[-1]
    'S15'
    """
    _check_bounds(depth, loops)
    _mode(G, source)
    ends = terminal_modes(G) if targets is None else frozenset(targets)
    for t in ends:
        _mode(G, t)
    yield from _paths(G, source, depth, loops, ends)


def _paths(G, source, depth, loops, ends) -> Iterator[tuple[str, ...]]:
    index, out = _index(G), _out(G)
    visits = {source: 1}
    path: list[str] = []

    def extend(mode: str) -> Iterator[tuple[str, ...]]:
        if len(path) >= depth:
            return
        for e in out[mode][0]:
            target = index[e][1]
            if visits.get(target, 0) > loops:
                continue
            path.append(e)
            visits[target] = visits.get(target, 0) + 1
            if target in ends:
                yield tuple(path)
            else:
                yield from extend(target)
            visits[target] -= 1
            path.pop()

    yield from extend(source)


def modes_of(G: nx.MultiDiGraph, source: str, edges: Iterable[str]) -> tuple[str, ...]:
    """The modes entered along ``edges`` from ``source``, self-loops not repeated.

    This is the ``modes`` of a simulation trace. Raises ``ModelError`` for an edge that
    does not leave the mode reached (see :func:`walk_error`).
    """
    edges = tuple(edges)
    bad = walk_error(G, source, edges)
    if bad is not None:
        raise ModelError(bad[1])
    out = [source]
    index = _index(G)
    for e in edges:
        target = index[e][1]
        if target != out[-1]:
            out.append(target)
    return tuple(out)


def walk_error(G: nx.MultiDiGraph, source: str, edges: Sequence[str]
               ) -> tuple[int, str] | None:
    """``None`` when ``edges`` is a walk of ``G`` from ``source``, else ``(i, reason)``.

    ``i`` is the position of the first edge that is unknown or does not leave the mode
    reached by the edges before it.

    Example
    -------
    >>> from hybrid.registry import load_model
    >>> G = load_model("water_tank").graph
    >>> walk_error(G, "fill1", ["to_tank2", "to_tank2"])
    (1, "edge 'to_tank2' leaves mode 'fill1', not 'fill2' (step 2)")
    """
    index = _index(G)
    mode = source
    for i, e in enumerate(edges):
        if e not in index:
            return i, f"no edge {e!r} in the graph (step {i + 1})"
        u, v = index[e]
        if u != mode:
            return i, f"edge {e!r} leaves mode {u!r}, not {mode!r} (step {i + 1})"
        mode = v
    return None


def split_self_loops(G: nx.MultiDiGraph, edges: Sequence[str]
                     ) -> tuple[tuple[str, ...], tuple[int, ...]]:
    """A run's edges as its path of transitions and the self-loops fired at each visit.

    Returns ``(path, counts)``: ``counts[k]`` is the number of self-loops fired in the
    ``k``-th mode visited (the visit before transition ``k``; the last entry is the visit
    the run ends in), so ``len(counts) == len(path) + 1``.

    Example
    -------
    >>> from hybrid.registry import load_model
    >>> G = load_model("bouncing_ball").graph
    >>> split_self_loops(G, ["bounce", "bounce"])
    ((), (2,))
    """
    index = _index(G)
    path, counts = [], [0]
    for e in edges:
        if e not in index:
            raise ModelError(f"no edge {e!r} in the graph")
        u, v = index[e]
        if u == v:
            counts[-1] += 1
        else:
            path.append(e)
            counts.append(0)
    return tuple(path), tuple(counts)


def prefix_tree(paths: Iterable[Sequence[str]]) -> dict[tuple[str, ...], tuple[str, ...]]:
    """The prefix tree of ``paths``: each prefix (the root is ``()``) -> its next edges.

    Children keep the order in which paths first use them; leaves map to ``()``.

    Example
    -------
    >>> tree = prefix_tree([("a", "b"), ("a", "c")])
    >>> tree[()], tree[("a",)], tree[("a", "c")]
    (('a',), ('b', 'c'), ())
    """
    children: dict[tuple[str, ...], dict[str, None]] = {(): {}}
    for p in paths:
        p = tuple(p)
        for k in range(len(p)):
            children.setdefault(p[:k], {})[p[k]] = None
            children.setdefault(p[:k + 1], {})
    return {k: tuple(v) for k, v in children.items()}
