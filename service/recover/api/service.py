"""Compatibility name: the session service moved to :mod:`recover.sessions.service`.

The HTTP layer (``recover.api``) keeps only routes, dependencies, schemas, the error table and
the app; the session core is the ``recover.sessions`` package (docs/ARCHITECTURE.md).
"""

from __future__ import annotations

from recover.sessions.service import SessionService

__all__ = ["SessionService"]
