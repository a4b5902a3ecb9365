"""Under docs/, pytest runs only the doctests of the Markdown pages (pyproject's ``--doctest-glob=*.md``).

The scripts and the Sphinx configuration are not test modules (``tests/test_docs.py`` tests them),
and the generated pages, the build output and the benchmark runs hold no example of their own.
"""

collect_ignore_glob = ["*.py", "_ext/*", "_build/*", "environments/*", "benchmark/*", "levels_benchmark/*"]
