// click-test: one button; clicking it ends the episode as a success.
QWEB.defineTask({
  setup: function (rng, area) {
    const b = document.createElement('button');
    b.id = 'subbtn';
    b.textContent = 'Click Me!';
    b.style.marginTop = rng.int(0, 120) + 'px';
    b.style.marginLeft = rng.int(0, 80) + 'px';
    b.addEventListener('click', function () { QWEB.finish(); });
    area.appendChild(b);
    return { fields: [['target', 'Click Me!']], utterance: 'Click the button.' };
  },
  goal: function () { return [{ selector: '#subbtn', check: 'clicked', terminal: true, field: 'target' }]; },
  oracleStep: function () { return { kind: 'click', element: document.getElementById('subbtn') }; },
});
