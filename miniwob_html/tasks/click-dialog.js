// click-dialog: 'Close the dialog box by clicking the "x".'
// A small dialog (title, a close "x" button, a few words, sometimes OK and/or Cancel
// buttons) at a random spot. Any dialog button ends the episode; success iff the
// close button "x" was clicked.
(function () {
  const WORDS = window.QWEB_WORDS;
  function sentence(rng, n) {
    const ws = [];
    for (let i = 0; i < n; i++) ws.push(rng.choice(WORDS));
    ws[0] = ws[0].charAt(0).toUpperCase() + ws[0].slice(1);
    return ws.join(' ') + '.';
  }
  QWEB.defineTask({
    setup: function (rng, area) {
      const width = rng.int(110, 151);
      const dlg = document.createElement('div');
      dlg.id = 'dialog';
      dlg.style.cssText = 'position:absolute;border:1px solid #777;background:#fafafa;box-shadow:1px 1px 3px #999;' +
        'width:' + width + 'px;left:' + rng.int(2, 158 - width) + 'px;top:' + rng.int(2, 60) + 'px;';
      const bar = document.createElement('div');
      bar.style.cssText = 'background:#ccd;padding:2px 3px;height:16px;line-height:16px;';
      const title = document.createElement('span');
      title.style.fontWeight = 'bold';
      const t = rng.choice(WORDS);
      title.textContent = t.charAt(0).toUpperCase() + t.slice(1);
      const close = document.createElement('button');
      close.id = 'close';
      close.textContent = 'x';
      close.title = 'Close';
      close.style.cssText = 'float:right;margin:0;padding:0 4px;line-height:14px;';
      bar.appendChild(title);
      bar.appendChild(close);
      const body = document.createElement('p');
      body.style.cssText = 'margin:4px;';
      body.textContent = sentence(rng, rng.int(3, 9));
      dlg.appendChild(bar);
      dlg.appendChild(body);
      const names = rng.shuffle(['OK', 'Cancel']).slice(0, rng.int(0, 3));
      if (names.length) {
        const row = document.createElement('div');
        row.style.cssText = 'text-align:right;padding:2px 3px 3px;';
        names.forEach(function (n) {
          const b = document.createElement('button');
          b.id = n.toLowerCase();
          b.textContent = n;
          b.addEventListener('click', function () { QWEB.finish(); });
          row.appendChild(b);
        });
        dlg.appendChild(row);
      }
      close.addEventListener('click', function () { dlg.style.display = 'none'; QWEB.finish(); });
      area.style.height = '166px';
      area.appendChild(dlg);
      return { fields: [['target', 'x']], utterance: 'Close the dialog box by clicking the "x".' };
    },
    goal: function () { return [{ selector: '#close', check: 'clicked', terminal: true, field: 'target' }]; },
    oracleStep: function () { return { kind: 'click', element: document.getElementById('close') }; },
  });
})();
