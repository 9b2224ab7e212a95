"""A headless smoke test of `python -m tr2.viser`: start the viewer, connect a websocket client as a
browser would, and receive the scene."""

import socket
import subprocess
import sys
import time

import pytest

viser = pytest.importorskip("viser")
websockets_sync = pytest.importorskip("websockets.sync.client")


def plain(msg: bytes) -> bytes:
    """A wire message's bytes, its zstd-compressed part (after a small length header) expanded."""
    import zstandard

    i = msg.find(b"\x28\xb5\x2f\xfd")
    return msg if i < 0 else msg[:i] + zstandard.ZstdDecompressor().decompressobj().decompress(msg[i:])


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


SCENES = {
    "stack-tower-2": (b"/table", b"/goals/0", b"/blocks/0", b"/hand", b"/plan/hand", b"/plan/tokens", b"/drag/block0"),
    "drawer-train": (b"/carcass", b"/drawers/0/box0", b"/pad_top", b"/plan/hand", b"/plan/object", b"/drag/drawer0"),
    "xmagical-gripper": (b"/goal", b"/debris/0", b"/robot", b"/plan/hand", b"/plan/tokens", b"/drag/debris2"),
}


@pytest.mark.parametrize("task", sorted(SCENES))
def test_the_viewer_serves_the_scene_over_its_websocket(task):
    port = free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "tr2.viser", "--task", task, "--port", str(port), "--autoplay", "--fps", "50"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
    )
    names = SCENES[task]
    try:
        received = b""
        deadline = time.time() + 60
        while time.time() < deadline and not all(n in received for n in names):
            try:
                # The browser client names its version as the subprotocol; the server checks it.
                url, protocol = f"ws://127.0.0.1:{port}", f"viser-v{viser.__version__}"
                with websockets_sync.connect(url, subprotocols=[protocol], open_timeout=5) as ws:
                    while time.time() < deadline and not all(n in received for n in names):
                        msg = ws.recv(timeout=10)
                        received += plain(msg) if isinstance(msg, bytes) else msg.encode()
            except (ConnectionRefusedError, OSError, TimeoutError):
                assert proc.poll() is None, proc.stdout.read().decode()
                time.sleep(0.5)
        # Node names travel as plain strings inside viser's msgpack messages.
        for name in names:
            assert name in received, f"{name!r} never arrived ({len(received)} bytes)"
    finally:
        proc.terminate()
        proc.wait(timeout=10)
