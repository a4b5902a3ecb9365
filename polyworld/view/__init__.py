"""Drawing: ``render`` (pygame frames of a world and its robot), ``plot`` (matplotlib
figures of shapes and C-space slices) and ``play`` (an environment under the keyboard).

The top layer of :mod:`polyworld`: nothing in ``geometry`` or ``sim`` imports it.
"""
