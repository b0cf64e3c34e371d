"""reports: rendering of results (HTML, Markdown, JSON, figures) and the command line.

The command line (:mod:`reports.cli`) lives here because it is the top layer: it may use
:mod:`hybrid`, :mod:`verify` and the renderers.
"""
