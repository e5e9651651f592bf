"""Endpoints that are not a working Dask scheduler, on 127.0.0.1, for the tests
and benchmarks of --scheduler-timeout: a listener that accepts and never answers,
and one that answers garbage."""

import socket
import threading
import time

#: What the garbage endpoint sends on every connection (an HTTP reply: its first
#: 8 bytes, read as Dask's frame length, are some 3.5e18).
GARBAGE = b"HTTP/1.1 200 OK\r\nContent-Length: 5\r\n\r\nhello" * 20


class Endpoint:
    """A TCP listener on a free port of 127.0.0.1, served by daemon threads:
    ``mode="silent"`` accepts and keeps each connection open without a byte,
    ``mode="garbage"`` sends :data:`GARBAGE` and keeps it open. Use as a context
    manager; ``address`` is ``tcp://127.0.0.1:PORT``."""

    def __init__(self, mode: str):
        assert mode in ("silent", "garbage")
        self.mode = mode
        self.sock = socket.socket()
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(64)
        self.port = self.sock.getsockname()[1]
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.accepted = 0
        self._conns = []
        self._stop = threading.Event()

    def _serve(self):
        self.sock.settimeout(0.1)
        while not self._stop.is_set():
            try:
                c, _ = self.sock.accept()
            except OSError:
                continue
            self.accepted += 1
            self._conns.append(c)
            if self.mode == "garbage":
                try:
                    c.sendall(GARBAGE)
                except OSError:
                    pass

    def __enter__(self):
        threading.Thread(target=self._serve, daemon=True).start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        time.sleep(0.15)
        for c in self._conns:
            c.close()
        self.sock.close()


def serve_forever(mode: str):
    """Run an endpoint in this process until killed, printing its port first."""
    with Endpoint(mode) as ep:
        print(ep.port, flush=True)
        while True:
            time.sleep(3600)


if __name__ == "__main__":
    import sys

    serve_forever(sys.argv[1])
