"""The session core (issue #12): sessions, the step pipeline, recovery modes, response views.

* :mod:`.modes` — the ONE list of recovery modes (:class:`~.modes.Mode`);
* :mod:`.service` — :class:`~.service.SessionService`: locks, the store, replay/catch-up;
* :mod:`.pipeline` — one step judged: plan, verdict, recovery, explanation, next state;
* :mod:`.results` — the typed results the pipeline produces (recovery, LLM usage);
* :mod:`.views` — the response bodies (the ``recover.api.schemas`` models), in one place.

Importing this package is cheap: :mod:`.modes` is used by the settings and the client's CLI,
so nothing heavier is imported here (``from recover.sessions.service import SessionService``).
"""

from __future__ import annotations

from .modes import MODES, Mode, ModeName

__all__ = ["MODES", "Mode", "ModeName"]
