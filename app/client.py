"""A small HTTP client that drives a running app exactly as its page does: log in, read the page config, run
events through Gradio's queue (``/gradio_api/queue/join`` + the ``/queue/data`` event stream).

For scripts, load tests and security tests: every call goes over HTTP with the session cookie, so it exercises
the same login check, gate and handlers as a browser.
"""

from __future__ import annotations

import json
import secrets
import time
from dataclasses import dataclass
from typing import Any

import httpx


class AppClientError(RuntimeError):
    """The server refused a request or an event failed."""

    def __init__(self, message: str, status: int | None = None) -> None:
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class CallTiming:
    """Seconds of the last call: ``total`` from joining the queue to the result, ``processing`` from the
    server's "process starts" to its "process completed" message (the handler's own time, roughly)."""

    total: float
    processing: float


@dataclass(frozen=True)
class Event:
    """One backend function of the page (a Gradio "dependency")."""

    fn_index: int
    api_name: str | None
    inputs: tuple[int, ...]
    outputs: tuple[int, ...]
    triggers: tuple[tuple[int | None, str], ...]


class AppClient:
    """One browser-like session (cookie + session id) against the app at ``url``."""

    def __init__(self, url: str, timeout: float = 60.0) -> None:
        self.http = httpx.Client(base_url=url.rstrip("/"), timeout=timeout, follow_redirects=False)
        self.session_hash = secrets.token_hex(8)
        self._config: dict[str, Any] | None = None
        self.values: dict[int, Any] = {}
        self.last_timing: CallTiming | None = None

    def close(self) -> None:
        self.http.close()

    def __enter__(self) -> AppClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------------------------------ login
    def login(self, name: str, password: str) -> None:
        response = self.http.post("/login", data={"username": name, "password": password})
        if response.status_code != 200:
            raise AppClientError(f"login refused for {name!r}: {response.status_code}", response.status_code)
        self._config = None

    # ------------------------------------------------------------------------------------------ page config
    @property
    def config(self) -> dict[str, Any]:
        if self._config is None:
            response = self.http.get("/config")
            if response.status_code != 200:
                raise AppClientError(f"config refused: {response.status_code}", response.status_code)
            self._config = response.json()
        return self._config

    def component_id(self, elem_id: str) -> int:
        for component in self.config["components"]:
            if component.get("props", {}).get("elem_id") == elem_id:
                return int(component["id"])
        raise KeyError(elem_id)

    def events(self) -> list[Event]:
        return [
            Event(
                fn_index=int(d["id"]),
                api_name=d.get("api_name"),
                inputs=tuple(d["inputs"]),
                outputs=tuple(d["outputs"]),
                triggers=tuple((t[0], t[1]) for t in d["targets"]),
            )
            for d in self.config["dependencies"]
            if d.get("backend_fn")
        ]

    def event(self, api_name: str) -> Event:
        for event in self.events():
            if event.api_name == api_name:
                return event
        raise KeyError(api_name)

    # ------------------------------------------------------------------------------------------ running
    def join(self, fn_index: int, data: list[Any], session_hash: str | None = None) -> str:
        """Put an event on the queue; returns its event id."""
        body = {
            "data": data,
            "event_data": None,
            "fn_index": fn_index,
            "trigger_id": None,
            "session_hash": session_hash or self.session_hash,
        }
        response = self.http.post("/gradio_api/queue/join", json=body)
        if response.status_code != 200:
            raise AppClientError(
                f"queue join refused: {response.status_code} {response.text}", response.status_code
            )
        return str(response.json()["event_id"])

    def wait(self, event_id: str, session_hash: str | None = None, joined: float | None = None) -> dict[str, Any]:
        """Read the session's event stream until ``event_id`` completes; returns its ``output``."""
        params = {"session_hash": session_hash or self.session_hash}
        joined = time.perf_counter() if joined is None else joined
        started = joined
        with self.http.stream("GET", "/gradio_api/queue/data", params=params) as response:
            if response.status_code != 200:
                raise AppClientError(f"queue data refused: {response.status_code}", response.status_code)
            for line in response.iter_lines():
                if not line.startswith("data:"):
                    continue
                message = json.loads(line[5:])
                if message.get("event_id") != event_id:
                    continue
                if message.get("msg") == "process_starts":
                    started = time.perf_counter()
                if message.get("msg") != "process_completed":
                    continue
                done = time.perf_counter()
                self.last_timing = CallTiming(total=done - joined, processing=done - started)
                if not message.get("success"):
                    raise AppClientError(f"event failed: {message.get('output')}")
                return dict(message["output"])
        raise AppClientError("the event stream ended before the event completed")

    def call(self, fn_index: int, data: list[Any], session_hash: str | None = None) -> list[Any]:
        """Run one event and return its output values (in the event's output order)."""
        joined = time.perf_counter()
        event_id = self.join(fn_index, data, session_hash)
        return list(self.wait(event_id, session_hash, joined).get("data", []))

    def run(self, api_name: str, changes: dict[str, Any] | None = None) -> dict[int, Any]:
        """Run the event called ``api_name`` like the page would: inputs from the values the page holds now
        (``self.values``, as left by earlier outputs) with ``changes`` (by component ``elem_id``) applied.
        Returns the outputs by component id and keeps them in ``self.values``."""
        event = self.event(api_name)
        for elem_id, value in (changes or {}).items():
            self.values[self.component_id(elem_id)] = value
        data = [self.values.get(component) for component in event.inputs]
        outputs = dict(zip(event.outputs, self.call(event.fn_index, data), strict=False))
        for component, value in outputs.items():
            if isinstance(value, dict) and value.get("__type__") == "update":
                if "value" in value:
                    self.values[component] = value["value"]
            else:
                self.values[component] = value
        return outputs

    def value(self, elem_id: str) -> Any:
        return self.values.get(self.component_id(elem_id))
