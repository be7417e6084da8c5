"""A tiny packet watcher: counts DDS (RTPS) packets on chosen network interfaces.

Used to show that DDS never leaves loopback during the test suite. It opens one
AF_PACKET raw socket per interface (needs CAP_NET_RAW, i.e. root here) and counts
UDP datagrams whose payload starts with the RTPS magic ``b"RTPS"`` (every DDS
discovery and data packet does). Pure Python: no tcpdump needed.

Reproduce by hand with tcpdump, if installed:
    tcpdump -ni eth0 'udp and udp[8:4] = 0x52545053'     # RTPS magic at UDP payload offset 0
"""
from __future__ import annotations

import os
import select
import socket
import struct
import threading
from collections import Counter

ETH_P_ALL = 0x0003
RTPS_MAGIC = b"RTPS"
PACKET_OUTGOING = 4  # sll_pkttype of a frame this host sent


def _is_up(name: str) -> bool:
    try:
        with open(f"/sys/class/net/{name}/operstate") as f:
            return f.read().strip() != "down"
    except OSError:
        return False


def interfaces(include_loopback: bool = False) -> list[str]:
    """Interfaces that can carry packets now (a DOWN one cannot leak anything)."""
    names = sorted(os.listdir("/sys/class/net"))
    return [n for n in names if (include_loopback or n != "lo") and _is_up(n)]


def _rtps_payload(frame: bytes) -> bool:
    """True if an Ethernet frame carries UDP whose payload starts with RTPS."""
    offset = 14  # Ethernet header (loopback frames carry a zeroed one too)
    if len(frame) < offset + 28:
        return False
    ethertype = struct.unpack_from("!H", frame, 12)[0]
    if ethertype == 0x0800:  # IPv4
        ihl = (frame[offset] & 0x0F) * 4
        proto, l4 = frame[offset + 9], offset + ihl
    elif ethertype == 0x86DD:  # IPv6 (no extension headers: DDS sends none)
        proto, l4 = frame[offset + 6], offset + 40
    else:
        return False
    return proto == 17 and frame[l4 + 8:l4 + 12] == RTPS_MAGIC


class RtpsWatch:
    """Count RTPS packets per interface in a background thread while active."""

    def __init__(self, names: list[str]) -> None:
        self.counts: Counter[str] = Counter()
        self._socks = {}
        for name in names:
            sock = socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL))
            sock.bind((name, 0))
            sock.setblocking(False)
            self._socks[sock] = name
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="rtps-watch", daemon=True)

    @classmethod
    def available(cls) -> bool:
        try:
            socket.socket(socket.AF_PACKET, socket.SOCK_RAW, socket.htons(ETH_P_ALL)).close()
            return True
        except (PermissionError, OSError, AttributeError):
            return False

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select(list(self._socks), [], [], 0.1)
            for sock in ready:
                try:
                    frame, addr = sock.recvfrom(65535)
                except BlockingIOError:
                    continue
                except OSError:  # interface went down: nothing more can leave through it
                    sock.close()
                    del self._socks[sock]
                    break
                name = self._socks[sock]
                # Off loopback only what this machine SENDS matters ("leaves loopback").
                if name != "lo" and addr[2] != PACKET_OUTGOING:
                    continue
                if _rtps_payload(frame):
                    self.counts[name] += 1

    def __enter__(self) -> "RtpsWatch":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        for sock in self._socks:
            sock.close()

    def total(self) -> int:
        return sum(self.counts.values())
