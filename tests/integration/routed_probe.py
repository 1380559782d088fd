#!/usr/bin/env python3
"""One probe of a routed path between two network namespaces' sockets.

  routed_probe.py listen ADDR PORT [GROUP]   print each datagram received for 2 s
                                               (joined to GROUP on ADDR's interface if given)
  routed_probe.py send SRC DST PORT TTL      send 5 datagrams "probe" from SRC to DST with TTL
                                               (DST may be a multicast group: sent out of SRC)
"""
import socket
import struct
import sys
import time


def listen(addr, port, group=None):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    if group:
        s.bind((group, port))
        mreq = struct.pack("4s4s", socket.inet_aton(group), socket.inet_aton(addr))
        s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
    else:
        s.bind((addr, port))
    s.settimeout(0.1)
    print("ready", flush=True)
    end = time.time() + 2.0
    got = 0
    while time.time() < end:
        try:
            s.recv(64)
            got += 1
        except socket.timeout:
            pass
    print("received", got, flush=True)


def send(src, dst, port, ttl):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((src, 0))
    if socket.inet_aton(dst)[0] >= 224:
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, ttl)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(src))
    else:
        s.setsockopt(socket.IPPROTO_IP, socket.IP_TTL, ttl)
    for _ in range(5):
        s.sendto(b"probe", (dst, port))
        time.sleep(0.05)


if __name__ == "__main__":
    if len(sys.argv) >= 4 and sys.argv[1] == "listen":
        listen(sys.argv[2], int(sys.argv[3]), sys.argv[4] if len(sys.argv) > 4 else None)
    elif len(sys.argv) == 6 and sys.argv[1] == "send":
        send(sys.argv[2], sys.argv[3], int(sys.argv[4]), int(sys.argv[5]))
    else:
        sys.exit(__doc__)
