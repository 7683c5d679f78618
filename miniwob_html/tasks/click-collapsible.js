// click-collapsible: "Expand the section below and click Submit."
// A collapsed section (header "Section #n"); its content (some filler text and a
// Submit button) is display:none until the header is clicked (clicking again
// collapses it). Clicking Submit ends the episode; success iff Submit was clicked.
(function () {
  const WORDS = window.QWEB_WORDS;
  function words(rng, n) {
    const out = [];
    for (let i = 0; i < n; i++) out.push(rng.choice(WORDS));
    return out.join(' ');
  }
  QWEB.defineTask({
    setup: function (rng, area) {
      const box = document.createElement('div');
      box.style.cssText = 'border:1px solid #aaa;border-radius:3px;margin:' + rng.int(0, 40) + 'px 2px 0 2px;';
      const hdr = document.createElement('div');
      hdr.id = 'hdr';
      hdr.style.cssText = 'background:#e4e4e4;padding:3px 4px;cursor:pointer;font-weight:bold;';
      const title = 'Section #' + rng.int(1, 10);
      const content = document.createElement('div');
      content.id = 'content';
      content.style.cssText = 'display:none;padding:3px;';
      const p = document.createElement('p');
      p.style.margin = '2px 0 4px 0';
      p.textContent = words(rng, rng.int(4, 12)) + '.';
      const sub = document.createElement('button');
      sub.id = 'subbtn';
      sub.textContent = 'Submit';
      sub.addEventListener('click', function () { QWEB.finish(); });
      if (rng() < 0.5) { content.appendChild(p); content.appendChild(sub); } else { content.appendChild(sub); content.appendChild(p); }
      function render(open) {
        hdr.textContent = (open ? '\u25be ' : '\u25b8 ') + title;
        content.style.display = open ? 'block' : 'none';
        hdr.classList.toggle('open', open);
      }
      hdr.addEventListener('click', function () { render(content.style.display === 'none'); });
      render(false);
      box.appendChild(hdr);
      box.appendChild(content);
      area.appendChild(box);
      return { fields: [['target', 'Submit']], utterance: 'Expand the section below and click Submit.' };
    },
    goal: function () { return [{ selector: '#subbtn', check: 'clicked', terminal: true, field: 'target' }]; },
    oracleStep: function () {
      const content = document.getElementById('content');
      if (content.style.display === 'none') return { kind: 'click', element: document.getElementById('hdr') };
      return { kind: 'click', element: document.getElementById('subbtn') };
    },
  });
})();
