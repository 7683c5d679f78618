// click-tab: 'Switch between the tabs to find and click on the link "<target>".'
// 2-4 tabs; only the active tab's panel is shown (the others are display:none).
// Each panel is a short paragraph whose words are partly links; link words are
// distinct across panels. Clicking any link ends the episode; success iff the link
// whose text is `target` was clicked. Clicking a tab header only switches panels.
(function () {
  const WORDS = window.QWEB_WORDS;
  let targetId = null;
  let targetPanel = 0;
  QWEB.defineTask({
    setup: function (rng, area) {
      const nTabs = rng.int(2, 5);
      const pool = rng.shuffle(WORDS);
      const strip = document.createElement('div');
      strip.id = 'tabs';
      strip.style.cssText = 'margin-top:' + rng.int(0, 20) + 'px;border-bottom:1px solid #888;height:19px;white-space:nowrap;';
      const tabs = [];
      const panels = [];
      const links = [];
      let w = 0;
      let k = 0;
      function show(j) {
        tabs.forEach(function (t, i) {
          t.classList.toggle('active', i === j);
          t.style.background = i === j ? '#fff' : '#ddd';
          t.style.borderBottomColor = i === j ? '#fff' : '#888';
        });
        panels.forEach(function (p, i) { p.style.display = i === j ? 'block' : 'none'; });
      }
      for (let i = 0; i < nTabs; i++) {
        const t = document.createElement('span');
        t.id = 'tab' + i;
        t.textContent = 'Tab ' + (i + 1);
        t.style.cssText = 'display:inline-block;padding:2px 3px;margin-right:1px;border:1px solid #888;font-size:11px;' +
          'border-radius:3px 3px 0 0;cursor:pointer;height:14px;';
        t.addEventListener('click', function () { show(i); });
        strip.appendChild(t);
        tabs.push(t);
        const p = document.createElement('p');
        p.id = 'panel' + i;
        p.style.cssText = 'margin:4px 2px;line-height:17px;';
        const nWords = rng.int(4, 11);
        const nLinks = rng.int(1, 4);
        const linkAt = rng.sample([0, 1, 2, 3, 4, 5, 6, 7, 8, 9].slice(0, nWords), nLinks);
        for (let j = 0; j < nWords; j++) {
          const word = pool[w++];
          if (j > 0) p.appendChild(document.createTextNode(' '));
          if (linkAt.indexOf(j) < 0) { p.appendChild(document.createTextNode(word)); continue; }
          const a = document.createElement('a');
          a.href = '#';
          a.id = 'link' + k++;
          a.textContent = word;
          a.addEventListener('click', function (ev) { ev.preventDefault(); QWEB.finish(); });
          p.appendChild(a);
          links.push([a, i]);
        }
        p.appendChild(document.createTextNode('.'));
        panels.push(p);
      }
      const pick = rng.choice(links);
      targetId = pick[0].id;
      targetPanel = pick[1];
      area.appendChild(strip);
      panels.forEach(function (p) { area.appendChild(p); });
      show(0);
      const target = pick[0].textContent;
      return { fields: [['target', target]], utterance: 'Switch between the tabs to find and click on the link "' + target + '".' };
    },
    goal: function () { return [{ selector: '#' + targetId, check: 'clicked', terminal: true, field: 'target' }]; },
    oracleStep: function (i, item) {
      if (document.getElementById('panel' + targetPanel).style.display === 'none') {
        return { kind: 'click', element: document.getElementById('tab' + targetPanel) };
      }
      return { kind: 'click', element: document.querySelector(item.selector) };
    },
  });
})();
