"""A multi-host test network on one machine: one network namespace per host, joined through TUN
devices to a relay that impairs every link like ``tc netem`` (random loss, fixed delay).

Why a relay and not a bridge + netem: this kernel has no ``sch_netem`` (``tc`` answers "qdisc kind
is unknown") and no NFQUEUE, so loss and delay are applied in user space. Each host has a TUN
interface with 10.213.8.(k+1)/24; the relay forwards every IPv4 packet to the host owning its
destination (multicast — DDS discovery — to every other host), after ``delay_s``, dropping a
``loss`` share at random (seeded). ``cut(host)`` drops everything to and from one host. With
``capture=True`` the relay also keeps every packet it forwards (``captured``, ``payload()``: the
link's packet capture, as tcpdump would take it).
Test support only (needs root, ``ip`` and /dev/net/tun).
"""

from __future__ import annotations

import fcntl
import heapq
import os
import random
import select
import shutil
import struct
import subprocess
import threading
import time
from pathlib import Path

TUNSETIFF = 0x400454CA
IFF_TUN, IFF_NO_PI = 0x0001, 0x1000


def unavailable() -> str | None:
    """Why a lab cannot be built here (None: it can)."""
    if os.geteuid() != 0:
        return "needs root for network namespaces"
    if not shutil.which("ip"):
        return "needs iproute2 (ip)"
    if not Path("/dev/net/tun").exists():
        return "needs /dev/net/tun"
    probe = f"swprobe{os.getpid()}"
    r = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if r.returncode:
        return f"cannot create a network namespace: {r.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


class Lab:
    def __init__(
        self, hosts: list[str], loss: float = 0.0, delay_s: float = 0.0, seed: int = 0, capture: bool = False
    ) -> None:
        self.hosts = list(hosts)
        self.capture = capture
        self.captured: list[bytes] = []
        """Every IPv4 packet forwarded (``capture=True``)."""
        self.loss, self.delay_s = loss, delay_s
        self.rng = random.Random(seed)
        tag = os.getpid() % 10000
        self.ns = {h: f"sw{tag}{h}" for h in self.hosts}
        self.addr = {h: f"10.213.8.{k + 1}" for k, h in enumerate(self.hosts)}
        self.fds: dict[str, int] = {}
        self.cut_hosts: set[str] = set()
        self.stats = {"forwarded": 0, "dropped": 0, "cut": 0}
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def sh(self, host: str, *cmd: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            ["ip", "netns", "exec", self.ns[host], *cmd], capture_output=True, text=True, check=True
        )

    def prefix(self, host: str) -> list[str]:
        """Command prefix that runs a process on ``host``."""
        return ["ip", "netns", "exec", self.ns[host]]

    def __enter__(self) -> Lab:
        try:
            for k, h in enumerate(self.hosts):
                ns = self.ns[h]
                subprocess.run(["ip", "netns", "add", ns], check=True, capture_output=True)
                self.sh(h, "ip", "link", "set", "lo", "up")
                fd = os.open("/dev/net/tun", os.O_RDWR)
                name = f"swt{os.getpid() % 1000}x{k}"
                fcntl.ioctl(fd, TUNSETIFF, struct.pack("16sH", name.encode(), IFF_TUN | IFF_NO_PI))
                os.set_blocking(fd, False)
                self.fds[h] = fd
                subprocess.run(["ip", "link", "set", name, "netns", ns], check=True, capture_output=True)
                self.sh(h, "ip", "link", "set", name, "name", "eth0")
                self.sh(h, "ip", "addr", "add", f"{self.addr[h]}/24", "dev", "eth0")
                self.sh(h, "ip", "link", "set", "eth0", "multicast", "on", "up")
                self.sh(h, "ip", "route", "add", "224.0.0.0/4", "dev", "eth0")
                for key in ("all", "eth0"):
                    self.sh(h, "sysctl", "-qw", f"net.ipv4.conf.{key}.rp_filter=0")
                self.sh(h, "sysctl", "-qw", "net.ipv6.conf.all.disable_ipv6=1")
        except BaseException:
            self.__exit__()
            raise
        self._thread = threading.Thread(target=self._relay, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)
        for fd in self.fds.values():
            os.close(fd)
        for ns in self.ns.values():
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)

    def cut(self, host: str) -> None:
        self.cut_hosts.add(host)

    def _relay(self) -> None:
        owner = {socket_bytes(a): h for h, a in self.addr.items()}
        by_fd = {fd: h for h, fd in self.fds.items()}
        due: list[tuple[float, int, str, bytes]] = []
        seq = 0
        while not self._stop.is_set():
            timeout = 0.05 if not due else max(0.0, min(0.05, due[0][0] - time.monotonic()))
            ready, _, _ = select.select(list(by_fd), [], [], timeout)
            now = time.monotonic()
            for fd in ready:
                src = by_fd[fd]
                while True:
                    try:
                        pkt = os.read(fd, 65535)
                    except BlockingIOError:
                        break
                    if len(pkt) < 20 or pkt[0] >> 4 != 4:
                        continue
                    dst = pkt[16:20]
                    targets = (
                        [h for h in self.hosts if h != src] if 224 <= dst[0] <= 239 else [owner.get(dst, "")]
                    )
                    for t in targets:
                        if not t:
                            continue
                        if src in self.cut_hosts or t in self.cut_hosts:
                            self.stats["cut"] += 1
                        elif self.rng.random() < self.loss:
                            self.stats["dropped"] += 1
                        else:
                            seq += 1
                            heapq.heappush(due, (now + self.delay_s, seq, t, pkt))
            now = time.monotonic()
            while due and due[0][0] <= now:
                _, _, t, pkt = heapq.heappop(due)
                try:
                    os.write(self.fds[t], pkt)
                    self.stats["forwarded"] += 1
                    if self.capture:
                        self.captured.append(pkt)
                except OSError:
                    self.stats["dropped"] += 1


def payload(packets: list[bytes], proto: int) -> bytes:
    """The TCP (6) or UDP (17) payloads of captured IPv4 packets, concatenated."""
    out = bytearray()
    for pkt in packets:
        if len(pkt) < 20 or pkt[9] != proto:
            continue
        ihl = (pkt[0] & 0x0F) * 4
        if proto == 6:
            out += pkt[ihl + (pkt[ihl + 12] >> 4) * 4 :]
        else:
            out += pkt[ihl + 8 :]
    return bytes(out)


def socket_bytes(addr: str) -> bytes:
    return bytes(int(x) for x in addr.split("."))
