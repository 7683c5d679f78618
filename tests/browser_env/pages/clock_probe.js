// Probes of the page clock for tests/browser_env/test_clock.py: an expression whose
// members each schedule timers, move the clock and return a trace of what ran when.
({
  /** Date and performance.now, timer order, arguments, strings, clearing, nesting, rAF. */
  timers: function () {
    const base = Date.now();
    const out = [];
    window.__clockProbe = out;
    out.push(['start', performance.now(), new Date().toISOString(), Date() === new Date().toString(),
      new Date('2020-02-02T00:00:00Z').getTime(), Date.parse('2020-02-02T00:00:00Z'), typeof Date.UTC]);
    setTimeout(function () { out.push(['t50', Date.now() - base, performance.now()]); }, 50);
    setTimeout(function () { out.push(['t10', performance.now()]); }, 10);
    setTimeout(function (a, b) { out.push(['args', a, b, performance.now()]); }, 10, 'x', 2);
    setTimeout("window.__clockProbe.push(['string', performance.now()])", 12);
    const iv = setInterval(function () { out.push(['interval', performance.now()]); }, 30);
    requestAnimationFrame(function (t) { out.push(['frame', t, performance.now()]); });
    const gone = setTimeout(function () { out.push(['cleared timer ran']); }, 5);
    clearTimeout(gone);
    setTimeout(function () {
      out.push(['outer', performance.now()]);
      setTimeout(function () { out.push(['inner', performance.now()]); }, 0);
    }, 20);
    setTimeout(function () { out.push(['same instant, later id', performance.now()]); }, 20);
    window.QWEB.advanceClock(45);
    out.push(['mid', performance.now(), Date.now() - base]);
    clearInterval(iv);
    window.QWEB.advanceClock(100);
    out.push(['end', performance.now(), Date.now() - base, window.QWEB.status().time_ms, new Date().toISOString()]);
    delete window.__clockProbe;
    return out;
  },

  /** The shared clock's episode tools: a dormant timer, rewind to time 0, a new epoch. */
  rewind: function () {
    const clock = window.__qwebClock;
    const out = [];
    const epoch = clock.epoch();
    const asleep = setTimeout(function () { out.push(['dormant timer ran']); }, 50);
    clock.makeDormant(asleep);
    setTimeout(function () { out.push(['pending', clock.now()]); }, 250);
    const iv = setInterval(function () { out.push(['interval', clock.now()]); }, 100);
    clock.advance(120);
    clearInterval(iv);
    out.push(['before', clock.now()]);
    clock.rewind(); // runs out the pending one-shot first
    out.push(['after', clock.now(), clock.epoch() - epoch, performance.now()]);
    setTimeout(function () { out.push(['next episode', clock.now(), new Date().toISOString()]); }, 10);
    clock.advance(10);
    clearTimeout(asleep);
    return out;
  },

  /** A 1 s animation driven by the time each frame reads: frames during a rewind and after it. */
  settleFrames: function () {
    const clock = window.__qwebClock;
    const frames = [];
    let progress = 0;
    const start = clock.now();
    function frame(t) {
      frames.push(t);
      progress = Math.min(1, (t - start) / 1000);
      if (progress < 1) requestAnimationFrame(frame);
    }
    requestAnimationFrame(frame);
    clock.advance(40); // two frames of the episode, 16 ms apart
    const inEpisode = frames.length;
    clock.rewind(); // the rest runs out, 250 ms apart
    const settled = frames.length - inEpisode;
    const after = [];
    requestAnimationFrame(function (t) { after.push(t); });
    clock.advance(20);
    return [frames.slice(0, inEpisode), settled, progress, after];
  },
})
