"""Free TCP ports on 127.0.0.1 for tests that start servers."""

from __future__ import annotations

import socket


def free_ports(n: int) -> list[int]:
    """``n`` distinct ports free now on 127.0.0.1.

    Every socket stays bound until all ``n`` are chosen, so the kernel cannot hand the
    same port out twice (binding one, closing it and binding again may return it again).
    """
    socks: list[socket.socket] = []
    try:
        for _ in range(n):
            s = socket.socket()
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def free_port() -> int:
    """One port free now on 127.0.0.1."""
    return free_ports(1)[0]
