// enter-text: type the given word into the box and press Submit.
(function () {
  const WORDS = ['apple', 'river', 'stone', 'maple', 'cloud', 'ember', 'tiger', 'lemon', 'piano', 'orbit',
    'delta', 'fable', 'grape', 'haven', 'ivory', 'jolly', 'karma', 'lunar', 'mango', 'noble'];
  QWEB.defineTask({
    setup: function (rng, area) {
      const word = rng.choice(WORDS);
      area.innerHTML = '<input type="text" id="tt"><br><button id="subbtn">Submit</button>';
      document.getElementById('subbtn').addEventListener('click', function () { QWEB.finish(); });
      return { fields: [['text', word]], utterance: 'Enter "' + word + '" into the text field and press Submit.' };
    },
    goal: function () { return [{ selector: '#tt', check: 'value', equals: QWEB.fieldValue('text'), field: 'text' }]; },
    oracleStep: function () { return { kind: 'type', element: document.getElementById('tt'), field: 'text' }; },
    oracleFinish: function () { return { kind: 'click', element: document.getElementById('subbtn') }; },
  });
})();
