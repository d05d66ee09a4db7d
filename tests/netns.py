"""Hosts made of network namespaces for multi-host tests: a simulator host with a bridge, and one host per
team joined to it by a veth link. DDS between them runs over UDP on those links only (discovery range
SUBNET, the shared-memory transport off so that every sample crosses a link), so nothing leaves the
namespaces: the machine's own interfaces never see a packet. Needs root and iproute2 (nftables for loss)."""
import os
import shutil
import subprocess
from dataclasses import dataclass, field

SUBNET = '10.77.{}.{}'


def sh(*argv: str, stdin: str | None = None) -> None:
    out = subprocess.run(argv, input=stdin, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f'{" ".join(argv)}: {out.stderr.strip()}')


def missing_tools() -> str | None:
    """Why namespaces cannot be made here, or None."""
    if os.geteuid() != 0:
        return 'needs root (ip netns)'
    if shutil.which('ip') is None:
        return 'needs iproute2 (Debian package iproute2)'
    return None


@dataclass
class Hosts:
    """The namespaces `<prefix>-sim`, `<prefix>-left`, `<prefix>-right`; `exec(host)` is the command prefix
    that runs a process on one of them."""
    prefix: str
    net: int                                  # third octet of 10.77.<net>.0/24, one per test run
    made: list[str] = field(default_factory=list)

    def name(self, host: str) -> str:
        return f'{self.prefix}-{host}'

    def exec(self, host: str) -> list[str]:
        return ['ip', 'netns', 'exec', self.name(host)]

    def env(self, domain: int) -> dict:
        """Environment for DDS processes inside the namespaces (widened discovery, UDP only)."""
        return dict(os.environ, ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET',
                    FASTDDS_BUILTIN_TRANSPORTS='UDPv4')

    def up(self) -> 'Hosts':
        for host in ('sim', 'left', 'right'):
            sh('ip', 'netns', 'add', self.name(host))
            self.made.append(self.name(host))
            sh(*self.exec(host), 'ip', 'link', 'set', 'lo', 'up')
        sh(*self.exec('sim'), 'ip', 'link', 'add', 'br0', 'type', 'bridge')
        sh(*self.exec('sim'), 'ip', 'addr', 'add', SUBNET.format(self.net, 1) + '/24', 'dev', 'br0')
        sh(*self.exec('sim'), 'ip', 'link', 'set', 'br0', 'up')
        sh(*self.exec('sim'), 'ip', 'route', 'add', '224.0.0.0/4', 'dev', 'br0')
        for i, host in enumerate(('left', 'right'), start=2):
            # made inside the namespaces, so the veth never appears among the machine's own interfaces
            sh(*self.exec('sim'), 'ip', 'link', 'add', f'to-{host}', 'type', 'veth', 'peer', 'name', 'net0',
               'netns', self.name(host))
            sh(*self.exec('sim'), 'ip', 'link', 'set', f'to-{host}', 'master', 'br0')
            sh(*self.exec('sim'), 'ip', 'link', 'set', f'to-{host}', 'up')
            sh(*self.exec(host), 'ip', 'addr', 'add', SUBNET.format(self.net, i) + '/24', 'dev', 'net0')
            sh(*self.exec(host), 'ip', 'link', 'set', 'net0', 'up')
            sh(*self.exec(host), 'ip', 'route', 'add', '224.0.0.0/4', 'dev', 'net0')
        return self

    def lose(self, host: str, percent: int) -> None:
        """Drop `percent` % of the UDP packets, at random, both ways on that host's link (nftables)."""
        if shutil.which('nft') is None:
            raise RuntimeError('needs nftables (Debian package nftables)')
        sh(*self.exec(host), 'nft', '-f', '-', stdin=f'''
table inet loss {{
  chain input {{
    type filter hook input priority 0;
    iifname "net0" meta l4proto udp numgen random mod 100 < {percent} drop;
  }}
  chain output {{
    type filter hook output priority 0;
    oifname "net0" meta l4proto udp numgen random mod 100 < {percent} drop;
  }}
}}''')

    def down(self) -> list[int]:
        """Delete the namespaces, killing what still runs in them; returns those PIDs (there should be none)."""
        left_behind = []
        for name in reversed(self.made):
            pids = subprocess.run(['ip', 'netns', 'pids', name], capture_output=True, text=True).stdout.split()
            for pid in map(int, pids):
                left_behind.append(pid)
                try:
                    os.kill(pid, 9)
                except ProcessLookupError:
                    pass
            subprocess.run(['ip', 'netns', 'del', name], capture_output=True)
        self.made.clear()
        return left_behind
