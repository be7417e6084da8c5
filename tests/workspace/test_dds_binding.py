"""DDS listens on loopback only: the sockets of a running node, read with `ss` by its PID.

The environment's Fast DDS profile (ros2_ws/dds/fastdds_loopback.xml) binds every
receiving socket to 127.0.0.1. Receiving sockets are the RTPS ports of the domain
(RTPS spec 9.6.1.1: 7400 + 250 domain + 10/11 + 2 participant for unicast, +0/+1 for
multicast). What the profile cannot change, and the test allows, is named in the
profile: with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, Jazzy's rmw appends its own UDP
transport, whose send-only sockets (ephemeral ports, outside the RTPS range) bind
0.0.0.0 and each interface; nothing is sent on them (the suite's packet watcher).
The negative control runs the same node without the profile: its receiving sockets
bind 0.0.0.0, and the same check fails.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from support.procs import wait_for
from support.rig import private_domain_env

pytestmark = [pytest.mark.ros, pytest.mark.timeout(90)]
HERE = Path(__file__).resolve().parent
PROFILE = Path(__file__).resolve().parents[2] / "ros2_ws" / "dds" / "fastdds_loopback.xml"


def udp_sockets(pid: int) -> list[tuple[str, int]]:
    """(local address, port) of every UDP socket the process holds (`ss -uapn`)."""
    out = subprocess.run(["ss", "-uapn"], capture_output=True, text=True, check=True).stdout
    found = []
    for line in out.splitlines():
        if f"pid={pid}," in line:
            local = line.split()[3]
            addr, _, port = local.rpartition(":")
            found.append((addr.strip("[]"), int(port)))
    return found


def rtps_ports(domain: int) -> range:
    """The ports RTPS uses to receive on this domain (multicast and unicast, 120 participants)."""
    base = 7400 + 250 * domain
    return range(base, base + 250)


def receiving_off_loopback(pid: int, domain: int) -> list[tuple[str, int]]:
    return [(a, p) for a, p in udp_sockets(pid) if p in rtps_ports(domain) and a != "127.0.0.1"]


def start_node(procs, env):
    proc = procs.start([sys.executable, str(HERE / "publisher_process.py"), "/test_binding"], env=env)
    assert wait_for(lambda: any(p in rtps_ports(int(env["ROS_DOMAIN_ID"])) for _, p in udp_sockets(proc.pid)), 30)
    time.sleep(0.5)  # every transport opened
    return proc


def test_a_node_started_from_the_workspace_setup_alone_listens_on_loopback_only(procs):
    """What a user's shell gets, not what this suite set: an empty environment, the README's
    ``source ros2_ws/install/setup.bash``, a node. Its environment pins discovery to LOCALHOST
    and names the loopback profile, and its receiving sockets bind 127.0.0.1."""
    # This worker's in-process domain (10-99): its RTPS ports lie below the kernel's ephemeral
    # range (32768-), so no send-only socket of the node's can land among them by chance (on a
    # process-band domain one did: 0.0.0.0:42214, a send socket, read as receiving).
    domain = int(os.environ["ROS_DOMAIN_ID"])
    assert 7400 + 250 * domain + 250 < 32768, domain
    setup = PROFILE.parents[1] / "install" / "setup.bash"
    script = f"source {setup} && exec python {HERE / 'publisher_process.py'} /test_binding_setup"
    proc = procs.start(["env", "-i", f"HOME={os.environ['HOME']}", f"ROS_DOMAIN_ID={domain}", "bash", "-c", script])
    assert wait_for(lambda: any(p in rtps_ports(domain) for _, p in udp_sockets(proc.pid)), 30), procs
    time.sleep(0.5)  # every transport opened
    environ = dict(item.split("=", 1) for item in Path(f"/proc/{proc.pid}/environ").read_text().split("\0") if "=" in item)
    assert environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
    assert environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") == str(PROFILE) and PROFILE.is_file()
    receiving = [(a, p) for a, p in udp_sockets(proc.pid) if p in rtps_ports(domain)]
    assert receiving and all(a == "127.0.0.1" for a, _ in receiving), udp_sockets(proc.pid)


def test_every_receiving_socket_of_a_node_binds_loopback(procs):
    env = dict(os.environ)
    proc = start_node(procs, env)
    sockets = udp_sockets(proc.pid)
    receiving = [(a, p) for a, p in sockets if p in rtps_ports(int(env["ROS_DOMAIN_ID"]))]
    assert receiving and all(a == "127.0.0.1" for a, _ in receiving), sockets
    assert receiving_off_loopback(proc.pid, int(env["ROS_DOMAIN_ID"])) == []


def test_without_the_profile_the_node_listens_on_every_interface(procs):
    env = dict(os.environ, FASTRTPS_DEFAULT_PROFILES_FILE="")  # the negative control: the check can fail
    proc = start_node(procs, env)
    assert receiving_off_loopback(proc.pid, int(env["ROS_DOMAIN_ID"])), udp_sockets(proc.pid)
