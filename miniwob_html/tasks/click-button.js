// click-button: "Click on the "<target>" button."
// Several buttons labelled with distinct words (QWEB_WORDS), mixed with a few plain
// text and input distractors. Clicking any button ends the episode; success iff the
// clicked button is the one labelled `target`.
(function () {
  const WORDS = window.QWEB_WORDS;
  let targetId = null;
  QWEB.defineTask({
    setup: function (rng, area) {
      const nButtons = rng.int(2, 7);
      const nOther = rng.int(0, 4);
      const words = rng.sample(WORDS, nButtons + nOther);
      const target = words[rng.int(0, nButtons)];
      const items = [];
      words.forEach(function (w, i) {
        let el;
        if (i < nButtons) {
          el = document.createElement('button');
          el.id = 'btn' + i;
          el.textContent = w;
          el.addEventListener('click', function () { QWEB.finish(); });
          if (w === target) targetId = el.id;
        } else if (rng() < 0.7) {
          el = document.createElement('span');
          el.className = 'word';
          el.textContent = w;
        } else {
          el = document.createElement('input');
          el.type = 'text';
          el.style.width = rng.int(30, 60) + 'px';
        }
        el.style.display = 'inline-block';
        el.style.margin = rng.int(2, 8) + 'px ' + rng.int(2, 12) + 'px';
        items.push(el);
      });
      const box = document.createElement('div');
      box.style.marginTop = rng.int(0, 35) + 'px';
      rng.shuffle(items).forEach(function (el) { box.appendChild(el); });
      area.appendChild(box);
      return { fields: [['target', target]], utterance: 'Click on the "' + target + '" button.' };
    },
    goal: function () {
      return [{ selector: '#' + targetId, check: 'clicked', terminal: true, field: 'target' }];
    },
    oracleStep: function (i, item) { return { kind: 'click', element: document.querySelector(item.selector) }; },
  });
})();
