"""``rumbo live``'s server as a process: what it refuses, what it serves, what it writes."""

from __future__ import annotations

import json

import pytest

from rumbo.cli import main

websockets_client = pytest.importorskip("websockets.sync.client")
from websockets.exceptions import InvalidHandshake  # a refused handshake (HTTP 403)


def _messages(url: str, count: int, **options) -> list[dict]:
    with websockets_client.connect(url, open_timeout=10, **options) as socket:
        return [json.loads(socket.recv(timeout=20)) for _ in range(count)]


def test_on_the_loopback_it_answers_the_page_and_its_stream(live):
    server = live("--simulate", "--speed", "20", "--duration", "30")
    status, page = server.get("/")
    assert status == 200 and b"rumbo live" in page
    assert server.get("/static/vendor/three.module.min.js")[0] == 200
    first = _messages(server.base.replace("http", "ws") + "ws", 3)
    assert [m["type"] for m in first[:2]] == ["hello", "reset"]
    assert first[2]["type"] in ("points", "status", "fit")


def test_on_the_loopback_it_refuses_other_host_names_and_origins(live):
    server = live("--simulate", "--duration", "5")
    port = server.base.rsplit(":", 1)[1].strip("/")
    assert server.get("/", Host=f"evil.example:{port}")[0] == 403  # DNS rebinding
    assert server.get("/", Host=f"localhost:{port}")[0] == 200
    status, body = server.post("/api/reset", Origin="http://evil.example")
    assert status == 403
    with pytest.raises(InvalidHandshake):
        _messages(server.base.replace("http", "ws") + "ws", 1, origin="http://evil.example")


def test_beyond_the_loopback_every_request_needs_the_token(live):
    server = live("--simulate", "--duration", "5", "--host", "0.0.0.0")
    assert "?token=" in server.url
    token = server.url.split("?token=")[1]
    assert server.get("/")[0] == 403
    assert server.get("/static/app.js")[0] == 403
    assert server.get("/api/state")[0] == 403
    assert server.get("/?token=wrong")[0] == 403
    assert server.post("/api/save")[0] == 403
    with pytest.raises(InvalidHandshake):
        _messages(server.base.replace("http", "ws") + "ws", 1)
    assert server.get(f"/?token={token}")[0] == 200
    assert server.get("/static/app.js", Cookie=f"rumbo_live_token={token}")[0] == 200
    hello = _messages(server.base.replace("http", "ws") + f"ws?token={token}", 1)[0]
    assert hello["type"] == "hello"


def test_save_and_export_write_into_the_session_folder_only(live, tmp_path):
    server = live("--simulate", "--speed", "30", "--duration", "40", "--method", "ellipsoid", "--refine")
    state = server.wait(lambda s: s["status"]["source"]["state"] == "ended", "the simulation's end")
    assert state["status"]["count"] == 4000
    status, saved = server.post("/api/save")
    assert status == 200 and saved["ok"], saved
    assert saved["command"] == f"rumbo fit {server.folder / 'session.csv'} --refine"
    out = tmp_path / "fit.json"
    assert main(["fit", str(server.folder / "session.csv"), "--refine", "-o", str(out), "--quiet"]) == 0
    assert (server.folder / saved["file"]).read_text() == out.read_text()
    status, exported = server.post("/api/export/c-header")
    assert status == 200 and (server.folder / exported["file"]).read_text() == exported["text"]
    status, refused = server.post("/api/export/ardupilot")  # counts: ArduPilot needs a field unit
    assert status == 400 and "field unit" in refused["message"]
    assert server.get(f"/files/{saved['file']}")[1] == out.read_bytes()
    assert server.get("/files/..%2F..%2Fetc%2Fpasswd")[0] == 404
    assert server.get("/files/session.csv")[0] == 404  # only what the page saved is offered
    assert sorted(p.name for p in server.folder.iterdir()) == sorted(["session.csv", saved["file"], exported["file"]])


def test_reset_keeps_the_recording_and_starts_a_new_segment(live):
    server = live("--simulate", "--speed", "20", "--duration", "10")
    server.wait(lambda s: s["status"]["count"] >= 300, "some samples")
    status, reply = server.post("/api/reset")
    assert status == 200 and reply["csv"].endswith("session-2.csv")
    state = server.wait(lambda s: s["status"]["segment"] == 2 and s["status"]["count"] > 0, "the new segment")
    assert state["status"]["csv"].endswith("session-2.csv")
    assert (server.folder / "session.csv").read_text().count("\n") > 300
