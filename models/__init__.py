"""The toolkit's model library.

Each module is a model: it defines ``build(variant=None)`` returning a
:class:`hybrid.automaton.HybridAutomaton`, and optionally ``VARIANTS`` (the variant names,
the default first). Models import only :mod:`hybrid`; the toolkit finds them through the
``hybrid.models`` entry-point group, as it finds a third-party package's models.
"""
