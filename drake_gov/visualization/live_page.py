"""The live meshcat page framed in any window: a small local front for Drake's Meshcat server.

Meshcat keeps an orthographic camera's left, top and bottom on a window resize and
stretches only its right edge (meshcat's ``set_3d_pane_size``), so Drake's live page
shows a 2-D scene left-anchored and cut in any window narrower than the one the camera
was set for. The recorded playback carries a script that refits the frustum
(``playback.framing_html``); Drake serves its own page and offers no way to add one.

``FramedMeshcatPage`` listens on a port of its own and answers a request for the page
with Drake's page plus that framing script; every other connection (meshcat's script,
its websocket, the download link) it relays byte for byte to Drake's server. Drake's own
address keeps working, unframed. Both listen on localhost unless told otherwise.

Why by hand: the standard library's ``http.server`` cannot hand a connection over to a
byte relay (the websocket), and a proxy library would be a dependency for a hundred lines.
"""

from __future__ import annotations

import socket
import threading
import urllib.request

from drake_gov.visualization.playback import framing_html
from drake_gov.visualization.scene import scene_box

#: The requests answered with the framed page (Drake serves its page at "/").
PAGE_PATHS = ("/", "/index.html", "/meshcat.html")
#: Bytes per relayed read; the longest request head read before relaying [bytes].
CHUNK = 65536
MAX_HEAD = 65536
#: Seconds to wait for Drake's server (it is in this process, so it answers at once).
UPSTREAM_TIMEOUT = 10.0


class FramedMeshcatPage:
    """Drake's meshcat page, framed for the scenario's scene in any window, on its own port.

    Args:
        meshcat: the ``pydrake.geometry.Meshcat`` (its server keeps running; this one fronts it).
        scenario: the Scenario whose scene box (workspace, else obstacles and path) is framed.
        host: the interface to listen on; "localhost" (the default) is this machine only.
        port: the port; 0 (the default) picks a free one.

    Use it as a context manager, or call ``close()``; ``url()`` is the address to open.
    """

    def __init__(self, meshcat, scenario, *, host: str = "localhost", port: int = 0):
        self._upstream = ("localhost", int(meshcat.port()))
        self._script = framing_html(scenario.dim, *scene_box(scenario))
        family, _, _, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
        self._server = socket.create_server(address[:2], family=family)
        self._host = host
        self._closed = False
        threading.Thread(target=self._serve, name="drake_gov-meshcat-page", daemon=True).start()

    def url(self) -> str:
        """The framed page's address, e.g. ``http://localhost:41234`` (localhost also when it
        listens on every interface: the address to open on this machine)."""
        host = "localhost" if self._host in ("", "0.0.0.0", "::") else self._host
        host = f"[{host}]" if ":" in host else host
        return f"http://{host}:{self.port()}"

    def port(self) -> int:
        """The port the framed page listens on."""
        return int(self._server.getsockname()[1])

    def close(self) -> None:
        """Stops listening; open connections end with their peers."""
        self._closed = True
        try:  # wakes the accept() blocked in the serving thread (close() alone would not, on Linux)
            self._server.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self._server.close()

    def __enter__(self) -> FramedMeshcatPage:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _serve(self) -> None:
        while not self._closed:
            try:
                client, _ = self._server.accept()
            except OSError:  # closed
                return
            threading.Thread(target=self._handle, args=(client,), daemon=True).start()

    def _handle(self, client: socket.socket) -> None:
        head = b""
        while b"\r\n\r\n" not in head and len(head) < MAX_HEAD:
            data = client.recv(CHUNK)
            if not data:
                client.close()
                return
            head += data
        request = head.split(b"\r\n", 1)[0].decode("latin-1").split()
        upgrade = b"upgrade: websocket" in head.lower()
        if len(request) >= 2 and request[0] == "GET" and request[1].split("?")[0] in PAGE_PATHS and not upgrade:
            self._send_page(client)
        else:
            self._relay(client, head)

    def _send_page(self, client: socket.socket) -> None:
        try:
            url = f"http://{self._upstream[0]}:{self._upstream[1]}/"
            with urllib.request.urlopen(url, timeout=UPSTREAM_TIMEOUT) as response:
                page = response.read().decode("utf-8")
            index = page.rfind("</body>")
            page = page + self._script if index < 0 else page[:index] + self._script + page[index:]
            body = page.encode("utf-8")
            client.sendall(b"HTTP/1.1 200 OK\r\nContent-Type: text/html; charset=utf-8\r\n"
                           + f"Content-Length: {len(body)}\r\n".encode() + b"Connection: close\r\n\r\n" + body)
        except OSError:  # Drake's server is gone (its Meshcat was deleted)
            try:
                client.sendall(b"HTTP/1.1 502 Bad Gateway\r\nContent-Length: 0\r\nConnection: close\r\n\r\n")
            except OSError:
                pass
        finally:
            client.close()

    def _relay(self, client: socket.socket, head: bytes) -> None:
        try:
            upstream = socket.create_connection(self._upstream, timeout=UPSTREAM_TIMEOUT)
            upstream.settimeout(None)
            upstream.sendall(head)
        except OSError:
            client.close()
            return

        def pump(source: socket.socket, sink: socket.socket) -> None:
            try:
                while data := source.recv(CHUNK):
                    sink.sendall(data)
            except OSError:
                pass
            finally:  # one side ended: end both, so the other pump returns too
                for end in (source, sink):
                    try:
                        end.shutdown(socket.SHUT_RDWR)
                    except OSError:
                        pass

        threading.Thread(target=pump, args=(upstream, client), daemon=True).start()
        pump(client, upstream)
        client.close()
        upstream.close()
