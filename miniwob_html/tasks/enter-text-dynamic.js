// enter-text-dynamic: 'Enter "<text>" into the text field and press Submit.'
// `text` is a random string of 3-6 letters and digits (a-z, A-Z, 0-9). Success iff
// the text box holds exactly `text` when Submit is clicked (Submit ends the episode).
(function () {
  const CHARS = 'abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789';
  QWEB.defineTask({
    setup: function (rng, area) {
      let text = '';
      const n = rng.int(3, 7);
      for (let i = 0; i < n; i++) text += CHARS.charAt(rng.int(0, CHARS.length));
      const box = document.createElement('div');
      box.style.cssText = 'margin:' + rng.int(0, 70) + 'px 0 0 ' + rng.int(0, 24) + 'px;';
      const input = document.createElement('input');
      input.type = 'text';
      input.id = 'tt';
      input.autocomplete = 'off';
      const sub = document.createElement('button');
      sub.id = 'subbtn';
      sub.textContent = 'Submit';
      sub.addEventListener('click', function () { QWEB.finish(); });
      box.appendChild(input);
      box.appendChild(document.createElement('br'));
      box.appendChild(sub);
      area.appendChild(box);
      return { fields: [['text', text]], utterance: 'Enter "' + text + '" into the text field and press Submit.' };
    },
    goal: function () { return [{ selector: '#tt', check: 'value', equals: QWEB.fieldValue('text'), field: 'text' }]; },
    oracleStep: function () { return { kind: 'type', element: document.getElementById('tt'), field: 'text' }; },
    oracleFinish: function () { return { kind: 'click', element: document.getElementById('subbtn') }; },
  });
})();
