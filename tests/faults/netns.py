"""Two test hosts on this machine: network namespaces `rt` and `gpu` joined by a veth link
(10.231.<k>.1 and .2), for the partition scenarios. Needs root (CAP_NET_ADMIN, CAP_SYS_ADMIN);
`available()` says whether this machine can make them."""

import os
import subprocess
from contextlib import contextmanager
from dataclasses import dataclass


@dataclass
class Hosts:
    rt_ns: str
    gpu_ns: str
    rt_ip: str
    gpu_ip: str
    rt_link: str  # the rt side's end of the veth link (in rt_ns)

    def run_in(self, ns: str, argv, **kw):
        return subprocess.Popen(["ip", "netns", "exec", ns, *argv], **kw)


def _ip(*args, check=True):
    return subprocess.run(["ip", *args], check=check, capture_output=True, text=True)


def available() -> bool:
    if os.geteuid() != 0:
        return False
    name = f"fpprobe{os.getpid() % 100000}"
    ok = _ip("netns", "add", name, check=False).returncode == 0
    if ok:
        _ip("netns", "del", name, check=False)
    return ok


@contextmanager
def two_hosts():
    k = os.getpid() % 200 + 20
    tag = f"{os.getpid() % 100000}"
    rt_ns, gpu_ns = f"fp_rt{tag}", f"fp_gpu{tag}"
    rt_link, gpu_link = f"fpr{tag}", f"fpg{tag}"
    rt_ip, gpu_ip = f"10.231.{k}.1", f"10.231.{k}.2"
    try:
        _ip("netns", "add", rt_ns)
        _ip("netns", "add", gpu_ns)
        _ip("link", "add", rt_link, "type", "veth", "peer", "name", gpu_link)
        _ip("link", "set", rt_link, "netns", rt_ns)
        _ip("link", "set", gpu_link, "netns", gpu_ns)
        for ns, link, ip in ((rt_ns, rt_link, rt_ip), (gpu_ns, gpu_link, gpu_ip)):
            _ip("-n", ns, "addr", "add", f"{ip}/24", "dev", link)
            _ip("-n", ns, "link", "set", "lo", "up")
            _ip("-n", ns, "link", "set", link, "up")
        yield Hosts(rt_ns, gpu_ns, rt_ip, gpu_ip, rt_link)
    finally:
        _ip("netns", "del", rt_ns, check=False)  # takes the veth pair with it
        _ip("netns", "del", gpu_ns, check=False)
