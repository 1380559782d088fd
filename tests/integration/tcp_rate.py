#!/usr/bin/python3
"""Measures TCP goodput between two testbed namespaces.

  tcp_rate.py serve PORT            accept one connection, read to EOF, print Mbit/s
  tcp_rate.py send HOST PORT BYTES  connect, send BYTES, close
"""
import socket
import sys
import time


def serve(port):
    with socket.socket() as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("0.0.0.0", port))
        s.listen(1)
        s.settimeout(20)
        conn, _ = s.accept()
        total = 0
        start = None
        with conn:
            while True:
                chunk = conn.recv(65536)
                if not chunk:
                    break
                if start is None:
                    start = time.monotonic()
                total += len(chunk)
        elapsed = time.monotonic() - start
        print(f"{total} bytes in {elapsed:.3f} s = {8e-6 * total / elapsed:.2f} Mbit/s")


def send(host, port, nbytes):
    for _ in range(50):
        try:
            s = socket.create_connection((host, port), timeout=5)
            break
        except OSError:
            time.sleep(0.1)
    else:
        sys.exit(f"cannot connect to {host}:{port}")
    with s:
        buf = b"x" * 65536
        left = nbytes
        while left > 0:
            n = s.send(buf[: min(left, len(buf))])
            left -= n


if __name__ == "__main__":
    if sys.argv[1] == "serve":
        serve(int(sys.argv[2]))
    else:
        send(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]))
