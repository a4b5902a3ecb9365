"""Registration of the polyworld environments with Gymnasium (string entry points: lazy)."""

from __future__ import annotations

__all__ = ["register_all", "ENV_IDS"]

#: Every registered environment ID, in the order of the README's table.
ENV_IDS: list[str] = []


def register_all() -> None:
    """Register every polyworld environment ID (idempotent)."""
