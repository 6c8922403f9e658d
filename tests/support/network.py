"""A peer on the network for tests: a TCP listener on 127.0.0.1 that accepts and never answers."""
import socket
import threading


class Listener:
    """A TCP listener on 127.0.0.1 that accepts connections and never answers (a silent or hostile
    'scheduler'); `accepted` counts the connections made to it."""

    def __init__(self):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(64)
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.accepted = 0
        self._held = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.accepted += 1
            self._held.append(conn)

    def close(self):
        self.sock.close()
        for c in self._held:
            c.close()
