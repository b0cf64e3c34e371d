"""Graph paths: enumeration bounds, self-loops, runs mapped to paths, prefix trees."""
import pytest

from hybrid import load_model
from hybrid.builder import ModelBuilder
from hybrid.errors import ModelError
from verify.paths import (mode_paths, modes_of, prefix_tree, self_loops, split_self_loops,
                          terminal_modes, transitions, walk_error)


def _diamond():
    """a -> b -> d, a -> c -> d, b <-> c, a self-loop on b; d terminal."""
    b = ModelBuilder("diamond")
    x = b.variable("x")
    for m in "abc":
        b.mode(m, flow={x: 1})
    b.mode("d", flow={x: 0}, terminal=True)
    for eid, src, dst in (("ab", "a", "b"), ("ac", "a", "c"), ("bd", "b", "d"),
                          ("cd", "c", "d"), ("bc", "b", "c"), ("cb", "c", "b"),
                          ("bb", "b", "b")):
        b.edge(eid, src, dst, guard=x >= 1)
    b.initial("a", {x: 0})
    return b.build().graph


def test_paths_through_distinct_modes_with_loops_zero():
    G = _diamond()
    paths = list(mode_paths(G, "a", depth=10, loops=0))
    assert sorted(paths) == sorted([("ab", "bd"), ("ab", "bc", "cd"), ("ac", "cd"),
                                    ("ac", "cb", "bd")])


def test_each_extra_loop_lets_every_mode_be_reentered_once_more():
    G = _diamond()
    one = set(mode_paths(G, "a", depth=10, loops=1))
    assert ("ab", "bc", "cb", "bd") in one and ("ab", "bc", "cb", "bc", "cd") in one
    assert ("ab", "bc", "cb", "bc", "cb", "bd") not in one  # b entered three times
    for p in one:
        entered = modes_of(G, "a", p)
        assert max(entered.count(m) for m in entered) <= 2


def test_depth_bounds_the_number_of_transitions():
    G = _diamond()
    assert set(mode_paths(G, "a", depth=2, loops=3)) == {("ab", "bd"), ("ac", "cd")}
    assert list(mode_paths(G, "a", depth=1, loops=3)) == []


def test_self_loops_are_not_part_of_paths():
    G = _diamond()
    assert self_loops(G, "b") == ("bb",) and "bb" not in transitions(G, "b")
    assert all("bb" not in p for p in mode_paths(G, "a", depth=6, loops=2))


def test_a_run_splits_into_its_path_and_its_self_loops_per_visit():
    G = _diamond()
    path, counts = split_self_loops(G, ["ab", "bb", "bb", "bc", "cd"])
    assert path == ("ab", "bc", "cd") and counts == (0, 2, 0, 0)
    assert modes_of(G, "a", ["ab", "bb", "bc"]) == ("a", "b", "c")


def test_walk_error_names_the_first_edge_that_does_not_leave_the_mode():
    G = _diamond()
    assert walk_error(G, "a", ["ab", "bd"]) is None
    assert walk_error(G, "a", ["ab", "cd"]) == (1, "edge 'cd' leaves mode 'c', not 'b' "
                                                   "(step 2)")
    assert walk_error(G, "a", ["zz"])[0] == 0
    with pytest.raises(ModelError, match="leaves mode"):
        modes_of(G, "a", ["cd"])


def test_prefix_tree_shares_prefixes():
    tree = prefix_tree([("ab", "bd"), ("ab", "bc", "cd"), ("ac", "cd")])
    assert tree[()] == ("ab", "ac")
    assert tree[("ab",)] == ("bd", "bc")
    assert tree[("ab", "bd")] == () and len(tree) == 7


def test_bad_inputs_raise_model_errors():
    G = _diamond()
    with pytest.raises(ModelError, match="no mode 'z'"):
        list(mode_paths(G, "z", depth=3, loops=0))
    with pytest.raises(ModelError, match="depth must be an integer >= 0"):
        list(mode_paths(G, "a", depth=-1, loops=0))
    with pytest.raises(ModelError, match="no mode 'q'"):
        list(mode_paths(G, "a", depth=3, loops=0, targets={"q"}))


def test_synchronizer_sweep_sequences_are_paths_of_the_default_enumeration():
    G = load_model("amt_synchronizer").graph
    assert terminal_modes(G) == frozenset({"S15"})
    paths = set(mode_paths(G, "S1", depth=12, loops=1))
    head = ("g1", "g2", "g11", "g25", "g34", "g38", "g40")
    for tail in (("g42s", "g47l", "g48"), ("g43s", "g47u", "g48"), ("g47", "g48"),
                 ("g43s", "lift_u", "g42s", "g47l", "g48")):
        assert head + tail in paths
    no_reentry = set(mode_paths(G, "S1", depth=12, loops=0))
    assert head + ("g43s", "lift_u", "g42s", "g47l", "g48") not in no_reentry
    assert len(no_reentry) == 239 and len(paths) == 35247   # with the D19 retreats
