// qweb sandbox: injected into every frame before the driver and the page's own scripts.
//
// Request interception sees HTTP(S) only. WebRTC's ICE gathering sends UDP datagrams (STUN
// binding requests, TURN allocations) to any address a page names, with content it shapes,
// and WebTransport speaks QUIC; neither passes the route that serves the sandbox. This
// removes their constructors from every window (Playwright runs init scripts in every
// frame, about:blank and script-less ones too), so a page cannot reach them; the launch
// flags (browser_env/browser.py) close the same channels in the browser itself.
(function () {
  'use strict';
  const CLOSED = /^(webkit)?RTC|^WebTransport/;
  const names = Object.getOwnPropertyNames(window);
  for (let i = 0; i < names.length; i++) {
    if (CLOSED.test(names[i])) delete window[names[i]];
  }
})();
