"""A fake OpenAI-compatible LLM endpoint for tests, demos and offline development.

RECOVER talks to LLMs through litellm, and litellm talks to any OpenAI-compatible server
through ``api_base``. Tests must not need the network, so this module ships a tiny server that
speaks just enough of that protocol (``POST /v1/chat/completions``, ``GET /v1/models``) to let
the *whole* client path run for real: HTTP, JSON parsing, timeouts, retries, usage and cost
accounting. It is the LLM counterpart of httpx's ``MockTransport`` and is meant to be reused in
your own tests::

    from recover.testing import FakeLLMServer, FakeReply

    with FakeLLMServer(["1. Walk to the mug.\\n2. Pick up the mug."]) as llm:
        # litellm: model="openai/gpt-4o", api_base=llm.url  (cost from litellm's local price map)
        ...
        assert llm.requests[0].json["temperature"] == 0

Replies are scripted. Pass a list (consumed in order) and/or a callable ``responder(request)``
used when the list is empty; each item is either a plain string (the assistant's text) or a
:class:`FakeReply` that can also set an HTTP status (429/500…), a delay (to provoke client
timeouts), a garbage body, a ``finish_reason`` or explicit usage. When nothing is scripted the
server answers ``default`` (an empty reply by default). Every request is recorded in
:attr:`FakeLLMServer.requests` and every completion body sent in :attr:`FakeLLMServer.responses`.

Usage numbers are *realistic, not exact*: about one token per four characters plus the
per-message overhead of OpenAI chat formatting (``tiktoken`` is deliberately not used: it would
need to download its vocabulary). Counts are deterministic, so tests can compare them.

It binds 127.0.0.1 on a free port and runs in a daemon thread; only the standard library is
used, so it can ship in the base distribution. ``python -m recover.testing --port 8001
--reply "navigate_to_obj(mug_1)"`` runs it standalone, e.g. for ``recover run --mode llm``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

__all__ = ["FakeLLMServer", "FakeReply", "RecordedRequest", "approx_tokens"]


@dataclass(frozen=True)
class FakeReply:
    """One scripted answer of the fake server.

    ``content`` is the assistant message. ``status`` other than 200 sends an OpenAI-style error
    body instead (429 is a rate limit, 500/503 a server error). ``delay_s`` sleeps before
    answering, which is how a client timeout is simulated. ``raw`` replaces the whole body with
    these bytes/text (garbage, truncated JSON, HTML…). ``usage`` overrides the computed token
    counts (``{"prompt_tokens": .., "completion_tokens": ..}``). ``headers`` are extra response
    headers (e.g. ``{"retry-after": "0"}``).
    """

    content: str | None = ""
    status: int = 200
    delay_s: float = 0.0
    raw: bytes | str | None = None
    usage: dict[str, int] | None = None
    finish_reason: str = "stop"
    headers: dict[str, str] = field(default_factory=dict)

    @classmethod
    def error(cls, status: int, message: str = "scripted failure", **kw: Any) -> FakeReply:
        """An HTTP error reply (e.g. ``FakeReply.error(429)``)."""
        return cls(content=message, status=status, **kw)

    @classmethod
    def timeout(cls, delay_s: float = 5.0, content: str = "") -> FakeReply:
        """A reply that arrives only after ``delay_s`` — longer than the client's timeout."""
        return cls(content=content, delay_s=delay_s)

    @classmethod
    def garbage(cls, raw: bytes | str = b"\x00<html>not json") -> FakeReply:
        """A 200 reply whose body is not a chat completion at all."""
        return cls(raw=raw)


@dataclass(frozen=True)
class RecordedRequest:
    """What the server received: method, path, headers and the decoded JSON body (or None)."""

    method: str
    path: str
    headers: dict[str, str]
    json: dict[str, Any] | None
    body: bytes
    received_at: float

    @property
    def messages(self) -> list[dict[str, Any]]:
        """The chat messages of a completion request ([] for other requests)."""
        if not self.json:
            return []
        msgs = self.json.get("messages")
        return list(msgs) if isinstance(msgs, list) else []

    @property
    def prompt_text(self) -> str:
        """All message contents joined — handy for ``assert "one gripper" in req.prompt_text``."""
        return "\n".join(_content_text(m.get("content")) for m in self.messages)


ReplyItem = str | FakeReply
Responder = Callable[[RecordedRequest], ReplyItem]


def approx_tokens(text: str) -> int:
    """Deterministic token estimate: ~4 characters per token, at least 1 for non-empty text."""
    return max(1, math.ceil(len(text) / 4)) if text else 0


def _content_text(content: Any) -> str:
    if isinstance(content, str):
        return content
    if isinstance(content, list):  # OpenAI "content parts"
        return "".join(str(p.get("text", "")) for p in content if isinstance(p, dict))
    return "" if content is None else str(content)


def _prompt_tokens(messages: list[dict[str, Any]]) -> int:
    # OpenAI chat formatting costs ~4 tokens per message plus 3 to prime the reply.
    return 3 + sum(4 + approx_tokens(_content_text(m.get("content"))) for m in messages)


class FakeLLMServer:
    """A scriptable OpenAI-compatible chat-completions server on 127.0.0.1 (see module doc).

    Parameters are keyword-only except the script. ``models`` is what ``GET /v1/models`` lists.
    ``port=0`` picks a free port. Use it as a context manager, or call :meth:`start` /
    :meth:`stop`. :attr:`url` is the ``api_base`` to give litellm (it ends in ``/v1``).
    """

    def __init__(
        self,
        replies: Iterable[ReplyItem] | None = None,
        *,
        responder: Responder | None = None,
        default: ReplyItem = "",
        models: Iterable[str] = ("gpt-4o", "fake-model"),
        host: str = "127.0.0.1",
        port: int = 0,
    ) -> None:
        self._queue: deque[ReplyItem] = deque(replies or ())
        self._responder = responder
        self._default = default
        self._models = list(models)
        self._host = host
        self._port = port
        self._lock = threading.Lock()
        self._stopping = threading.Event()
        self._ids = itertools.count(1)
        self._httpd: ThreadingHTTPServer | None = None
        self._thread: threading.Thread | None = None
        self.requests: list[RecordedRequest] = []
        #: The chat-completion bodies sent back (successful replies only), in order.
        self.responses: list[dict[str, Any]] = []

    # -- lifecycle -------------------------------------------------------------------------
    def start(self) -> FakeLLMServer:
        """Bind and serve in a daemon thread; returns self."""
        if self._httpd is not None:
            return self
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, format: str, *args: Any) -> None:
                pass  # keep test output clean

            def do_GET(self) -> None:
                server._handle(self, "GET")

            def do_POST(self) -> None:
                server._handle(self, "POST")

        httpd = ThreadingHTTPServer((self._host, self._port), Handler)
        httpd.daemon_threads = True
        httpd.block_on_close = False
        self._httpd = httpd
        self._stopping.clear()
        self._thread = threading.Thread(
            target=httpd.serve_forever, kwargs={"poll_interval": 0.05},
            name="FakeLLMServer", daemon=True,
        )
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving; delayed replies still sleeping are released at once."""
        self._stopping.set()
        if self._httpd is not None:
            self._httpd.shutdown()
            self._httpd.server_close()
        if self._thread is not None:
            self._thread.join(timeout=5)
        self._httpd = None
        self._thread = None

    def __enter__(self) -> FakeLLMServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- scripting -------------------------------------------------------------------------
    @property
    def port(self) -> int:
        if self._httpd is None:
            raise RuntimeError("FakeLLMServer is not running; use it as a context manager")
        return int(self._httpd.server_address[1])

    @property
    def url(self) -> str:
        """The ``api_base`` for litellm / the OpenAI SDK, e.g. ``http://127.0.0.1:50123/v1``."""
        return f"http://{self._host}:{self.port}/v1"

    def push(self, *replies: ReplyItem) -> None:
        """Append replies to the script (consumed first-in, first-out)."""
        with self._lock:
            self._queue.extend(replies)

    def set_responder(self, responder: Responder | None) -> None:
        """Answer with ``responder(request)`` whenever the scripted queue is empty."""
        with self._lock:
            self._responder = responder

    @property
    def completion_requests(self) -> list[RecordedRequest]:
        """Only the chat-completion requests, in arrival order."""
        with self._lock:
            return [r for r in self.requests if r.path.rstrip("/").endswith("chat/completions")]

    def reset(self) -> None:
        """Forget recorded requests and the remaining script."""
        with self._lock:
            self.requests.clear()
            self.responses.clear()
            self._queue.clear()

    # -- HTTP ------------------------------------------------------------------------------
    def _next_reply(self, req: RecordedRequest) -> ReplyItem:
        with self._lock:
            if self._queue:
                return self._queue.popleft()
            responder = self._responder
        if responder is not None:
            return responder(req)
        return self._default

    def _handle(self, h: BaseHTTPRequestHandler, method: str) -> None:
        length = int(h.headers.get("content-length") or 0)
        body = h.rfile.read(length) if length else b""
        try:
            payload = json.loads(body) if body else None
            if not isinstance(payload, dict):
                payload = None
        except ValueError:
            payload = None
        path = h.path.split("?", 1)[0]
        req = RecordedRequest(method, path, {k.lower(): v for k, v in h.headers.items()},
                              payload, body, time.time())
        with self._lock:
            self.requests.append(req)

        norm = "/" + path.strip("/")
        if norm.startswith("/v1/"):
            norm = norm[3:]
        if method == "GET" and norm == "/models":
            self._send_json(h, 200, {"object": "list", "data": [
                {"id": m, "object": "model", "created": 0, "owned_by": "recover-testing"}
                for m in self._models]})
            return
        if method == "POST" and norm == "/chat/completions":
            if payload is None:
                self._send_error(h, 400, "request body is not a JSON object", "invalid_request_error")
                return
            if payload.get("stream"):
                self._send_error(h, 400, "streaming is not supported by FakeLLMServer",
                                 "invalid_request_error")
                return
            try:
                item = self._next_reply(req)
            except Exception as exc:  # noqa: BLE001 - a responder bug should be visible, not a hang
                self._send_error(h, 500, f"responder raised {exc!r}", "server_error")
                return
            self._reply(h, req, item)
            return
        self._send_error(h, 404, f"no route {method} {path}", "not_found")

    def _reply(self, h: BaseHTTPRequestHandler, req: RecordedRequest, item: ReplyItem) -> None:
        reply = item if isinstance(item, FakeReply) else FakeReply(content=str(item))
        if reply.delay_s > 0 and self._stopping.wait(reply.delay_s):
            return  # server stopping: drop the delayed reply
        try:
            if reply.raw is not None:
                raw = reply.raw.encode() if isinstance(reply.raw, str) else reply.raw
                self._send_bytes(h, reply.status, raw, "application/json", reply.headers)
                return
            if reply.status != 200:
                kind = {429: "rate_limit_exceeded", 401: "invalid_api_key"}.get(
                    reply.status, "server_error")
                self._send_error(h, reply.status, reply.content or "error", kind, reply.headers)
                return
            assert req.json is not None
            model = str(req.json.get("model") or "fake-model")
            text = reply.content
            usage = dict(reply.usage) if reply.usage else {
                "prompt_tokens": _prompt_tokens(req.messages),
                "completion_tokens": approx_tokens(text or ""),
            }
            usage["total_tokens"] = usage.get("prompt_tokens", 0) + usage.get("completion_tokens", 0)
            body = {
                "id": f"chatcmpl-fake-{next(self._ids)}",
                "object": "chat.completion",
                "created": int(time.time()),
                "model": model,
                "system_fingerprint": "fp_recover_testing",
                "choices": [{
                    "index": 0,
                    "message": {"role": "assistant", "content": text},
                    "logprobs": None,
                    "finish_reason": reply.finish_reason,
                }],
                "usage": usage,
            }
            with self._lock:
                self.responses.append(body)
            self._send_json(h, 200, body, reply.headers)
        except (BrokenPipeError, ConnectionResetError):
            pass  # the client gave up (timeout): nothing to do

    def _send_error(self, h: BaseHTTPRequestHandler, status: int, message: str, kind: str,
                    headers: dict[str, str] | None = None) -> None:
        self._send_json(h, status, {"error": {"message": message, "type": kind,
                                              "param": None, "code": kind}}, headers)

    def _send_json(self, h: BaseHTTPRequestHandler, status: int, obj: Any,
                   headers: dict[str, str] | None = None) -> None:
        self._send_bytes(h, status, json.dumps(obj).encode(), "application/json", headers)

    @staticmethod
    def _send_bytes(h: BaseHTTPRequestHandler, status: int, data: bytes, ctype: str,
                    headers: dict[str, str] | None = None) -> None:
        h.send_response(status)
        h.send_header("content-type", ctype)
        h.send_header("content-length", str(len(data)))
        for k, v in (headers or {}).items():
            h.send_header(k, v)
        h.end_headers()
        h.wfile.write(data)
        h.wfile.flush()


def main(argv: list[str] | None = None) -> None:
    """Run the fake server in the foreground (``python -m recover.testing``)."""
    p = argparse.ArgumentParser(description="Fake OpenAI-compatible LLM server for RECOVER demos")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8001)
    p.add_argument("--reply", action="append", default=[],
                   help="a scripted reply (repeatable, used in order); \\n becomes a newline")
    p.add_argument("--script", help="JSON file: a list of reply strings")
    p.add_argument("--default", default="", help="reply once the script is used up")
    args = p.parse_args(argv)
    replies: list[ReplyItem] = [r.replace("\\n", "\n") for r in args.reply]
    if args.script:
        with open(args.script, encoding="utf-8") as f:
            replies.extend(str(x) for x in json.load(f))
    server = FakeLLMServer(replies, default=args.default.replace("\\n", "\n"),
                           host=args.host, port=args.port)
    with server:
        print(f"FakeLLMServer listening; api_base={server.url}", flush=True)
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass


if __name__ == "__main__":
    main()
