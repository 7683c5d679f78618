// click-pie: a round "pie" menu. Clicking the central button opens (or closes)
// a circle of 3-8 items, each labelled with one letter or digit; the items are
// display:none while the pie is closed.
// Instruction: 'Open the pie menu and click the item labelled "<target>".'
// Field `target`: the label of one of the items (A-Z or 0-9).
// Clicking any item ends the episode; success iff the clicked item is the target.
(function () {
  const LABELS = 'ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789'.split('');
  const SIZE = 22; // item diameter, px
  const style = document.createElement('style');
  style.textContent = [
    '#pie { position: relative; width: 156px; height: 166px; }',
    '#pie .item, #pie #pie-open { position: absolute; border-radius: 50%; margin: 0; padding: 0;',
    '  text-align: center; font-weight: bold; cursor: pointer; box-sizing: border-box; }',
    '#pie .item { width: ' + SIZE + 'px; height: ' + SIZE + 'px; line-height: ' + (SIZE - 2) + 'px;',
    '  font-size: 12px; background: #cde; border: 1px solid #579; }',
    '#pie .item:hover { background: #9bd; }',
    '#pie #pie-open { width: 30px; height: 30px; font-size: 16px; background: #fc6; border: 1px solid #a70; }',
    '#pie.open #pie-open { background: #fa3; }',
  ].join('\n');
  document.head.appendChild(style);

  let targetId = null;

  QWEB.defineTask({
    setup: function (rng, area) {
      const n = rng.int(3, 9);
      const labels = rng.sample(LABELS, n);
      const k = rng.int(0, n);
      const pie = document.createElement('div');
      pie.id = 'pie';
      area.appendChild(pie);
      const radius = rng.int(44, 58);
      const cx = rng.int(radius + SIZE / 2 + 1, 156 - radius - SIZE / 2);
      const cy = rng.int(radius + SIZE / 2 + 1, 166 - radius - SIZE / 2);
      const open = document.createElement('button');
      open.id = 'pie-open';
      open.textContent = '+';
      open.style.left = (cx - 15) + 'px';
      open.style.top = (cy - 15) + 'px';
      pie.appendChild(open);
      const start = rng() * 2 * Math.PI;
      const items = [];
      for (let i = 0; i < n; i++) {
        const a = start + (2 * Math.PI * i) / n;
        const it = document.createElement('div');
        it.className = 'item';
        it.id = 'pie-' + i;
        it.textContent = labels[i];
        it.style.left = Math.round(cx + radius * Math.cos(a) - SIZE / 2) + 'px';
        it.style.top = Math.round(cy + radius * Math.sin(a) - SIZE / 2) + 'px';
        it.style.display = 'none';
        it.addEventListener('click', function () { QWEB.finish(); });
        pie.appendChild(it);
        items.push(it);
      }
      open.addEventListener('click', function () {
        const show = !pie.classList.contains('open');
        pie.classList.toggle('open', show);
        for (const it of items) it.style.display = show ? 'block' : 'none';
      });
      targetId = items[k].id;
      return { fields: [['target', labels[k]]], utterance: 'Open the pie menu and click the item labelled "' + labels[k] + '".' };
    },
    goal: function () {
      return [{ selector: '#' + targetId, check: 'clicked', terminal: true, field: 'target' }];
    },
    oracleStep: function () {
      const el = document.getElementById(targetId);
      return { kind: 'click', element: el.style.display === 'none' ? document.getElementById('pie-open') : el };
    },
  });
})();
