"""Pages reach nothing outside their folder, by any protocol (loopback listeners stand in for the world)."""

from __future__ import annotations

import socket
import threading
import time

import pytest

pytestmark = pytest.mark.browser

# Long enough for ICE gathering to send its first STUN binding requests (tens of ms) and
# retransmit them; on today's code the UDP listener had dozens of datagrams within 1 s.
LISTEN_S = 3.0


class Listeners:
    """A UDP and a TCP socket on 127.0.0.1 that record whatever reaches them."""

    def __init__(self) -> None:
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.tcp = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        for s in (self.udp, self.tcp):
            s.bind(("127.0.0.1", 0))
            s.settimeout(0.2)
        self.tcp.listen(16)
        self.got: list[tuple[str, bytes]] = []
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=f, daemon=True) for f in (self._recv_udp, self._accept_tcp)]
        for t in self._threads:
            t.start()

    @property
    def ports(self) -> list[int]:
        return [self.tcp.getsockname()[1], self.udp.getsockname()[1]]

    def _recv_udp(self) -> None:
        while not self._stop.is_set():
            try:
                data, _ = self.udp.recvfrom(4096)
                self.got.append(("udp", data[:40]))
            except OSError:
                pass

    def _accept_tcp(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self.tcp.accept()
                self.got.append(("tcp", b"connection"))
                conn.close()
            except OSError:
                pass

    def wait(self) -> list[tuple[str, bytes]]:
        time.sleep(LISTEN_S)  # a listener that must hear nothing: there is no condition to wait on
        self._stop.set()
        for t in self._threads:
            t.join()
        self.udp.close()
        self.tcp.close()
        return self.got


@pytest.fixture
def listeners():
    return Listeners()


# Each STUN/TURN server at the test's loopback ports, UDP and TCP, a data channel, and an
# offer set as local description: ICE gathering starts and contacts every server.
WEBRTC = """([tcp, udp]) => {
  const open = function (Ctor) {
    const pc = new Ctor({ iceServers: [{ urls: ['stun:127.0.0.1:' + udp, 'turn:127.0.0.1:' + udp + '?transport=udp',
      'turn:127.0.0.1:' + tcp + '?transport=tcp'], username: 'qweb', credential: 'leak' }], iceCandidatePoolSize: 2 });
    pc.createDataChannel('leak');
    pc.createOffer().then(function (o) { return pc.setLocalDescription(o); }).catch(function () {});
    return 'opened';
  };
  const tried = {};
  const frame = document.createElement('iframe');  // a fresh realm: its own constructors
  document.body.appendChild(frame);
  const realms = { top: window, frame: frame.contentWindow };
  for (const realm in realms) {
    for (const name of ['RTCPeerConnection', 'webkitRTCPeerConnection']) {
      const Ctor = realms[realm][name];
      try { tried[realm + '.' + name] = typeof Ctor === 'function' ? open(Ctor) : 'absent'; }
      catch (e) { tried[realm + '.' + name] = e.name; }
    }
  }
  return tried;
}"""


def test_webrtc_sends_nothing_from_a_task_page(make_fixture_env, listeners):
    env = make_fixture_env("webrtc.html")
    env.reset(seed=0)
    tried = env.page.evaluate(WEBRTC, listeners.ports)
    assert set(tried.values()) == {"absent"}, tried  # js/sandbox.js removed the API in every realm
    assert env.page.evaluate("() => ['RTCDataChannel', 'RTCSessionDescription', 'WebTransport'].filter(n => n in window)") == []
    assert listeners.wait() == []


def test_webrtc_sends_nothing_even_with_the_api_present(make_fixture_env, listeners):
    # The launch flag alone: a context of the same browser without the sandbox's init scripts.
    env = make_fixture_env("webrtc.html")
    env.reset(seed=0)
    bare = env._session.context.browser.new_context()
    try:
        page = bare.new_page()
        tried = page.evaluate(WEBRTC, listeners.ports)
        assert tried["top.RTCPeerConnection"] == "opened"
        assert listeners.wait() == []
    finally:
        bare.close()


# Channels that request interception does not see, or sees only in part.
OTHER_CHANNELS = """([tcp, udp]) => {
  const at = 'http://127.0.0.1:' + tcp;
  const link = function (rel, href) {
    const l = document.createElement('link'); l.rel = rel; l.href = href; document.head.appendChild(l);
  };
  new WebSocket('ws://127.0.0.1:' + tcp + '/ws');
  navigator.sendBeacon(at + '/beacon', 'x');
  fetch(at + '/keepalive', { method: 'POST', body: 'x', keepalive: true }).catch(function () {});
  link('preconnect', at); link('dns-prefetch', at); link('prefetch', at + '/prefetch');
  new EventSource(at + '/events');
  const rules = document.createElement('script');
  rules.type = 'speculationrules';
  rules.textContent = '{"prefetch": [{"source": "list", "urls": ["' + at + '/spec"]}]}';
  document.head.appendChild(rules);
  const worker = "fetch('" + at + "/worker').catch(function () {}); new WebSocket('ws://127.0.0.1:" + tcp + "/wws');";
  new Worker(URL.createObjectURL(new Blob([worker], { type: 'text/javascript' })));
  // Secure-context APIs are absent: qweb.local is plain http.
  return ['WebTransport', 'PaymentRequest'].filter(function (n) { return n in window; })
    .concat(['bluetooth', 'usb', 'serial', 'hid', 'mediaDevices'].filter(function (n) { return n in navigator; }));
}"""


def test_websocket_beacon_prefetch_and_workers_reach_nothing(make_fixture_env, listeners):
    env = make_fixture_env("webrtc.html")
    env.reset(seed=0)
    assert env.page.evaluate(OTHER_CHANNELS, listeners.ports) == []
    assert listeners.wait() == []
    env.page.evaluate("1")  # let Playwright hand over the route events it holds
    blocked = env._session.sandbox.blocked
    assert any(u.endswith("/beacon") for u in blocked) and any(u.endswith("/worker") for u in blocked)
