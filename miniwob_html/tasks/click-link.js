// click-link: 'Click on the link "<target>".'
// A paragraph of random distinct words, some of which are links (<a href="#">).
// Clicking any link ends the episode; success iff the link whose text is `target`
// was clicked.
(function () {
  const WORDS = window.QWEB_WORDS;
  let targetId = null;
  QWEB.defineTask({
    setup: function (rng, area) {
      const nWords = rng.int(12, 26);
      const nLinks = rng.int(2, 6);
      const words = rng.sample(WORDS, nWords);
      const linkAt = rng.sample(words.map(function (_, i) { return i; }), nLinks);
      const target = words[rng.choice(linkAt)];
      const p = document.createElement('p');
      p.id = 'text';
      p.style.cssText = 'margin:' + rng.int(0, 30) + 'px 2px 0 2px;line-height:17px;';
      let k = 0;
      words.forEach(function (w, i) {
        if (i > 0) p.appendChild(document.createTextNode(' '));
        if (linkAt.indexOf(i) < 0) { p.appendChild(document.createTextNode(w)); return; }
        const a = document.createElement('a');
        a.href = '#';
        a.id = 'link' + k++;
        a.textContent = w;
        if (w === target) targetId = a.id;
        a.addEventListener('click', function (ev) { ev.preventDefault(); QWEB.finish(); });
        p.appendChild(a);
      });
      p.appendChild(document.createTextNode('.'));
      area.appendChild(p);
      return { fields: [['target', target]], utterance: 'Click on the link "' + target + '".' };
    },
    goal: function () { return [{ selector: '#' + targetId, check: 'clicked', terminal: true, field: 'target' }]; },
    oracleStep: function (i, item) { return { kind: 'click', element: document.querySelector(item.selector) }; },
  });
})();
