// choose-list: a drop-down <select> of 5-15 words (none selected at first) and Submit.
// Instruction: 'Select <target> from the list and click Submit.'
// Field `target`: one of the options (words from a list of 121).
// Success iff Submit is clicked while the select's value is the target.
// (Agents choose an option by typing its text into the select; see driver.js.)
(function () {
  const WORDS = ('acorn anchor antelope apricot badger bagel bamboo banjo barley beetle biscuit bison ' +
    'blossom bonnet bramble buffalo cabbage cactus camel candle canyon carrot cashew cedar cello cherry ' +
    'chestnut cobra comet coral cricket crystal cypress daisy dolphin donkey dragon eagle falcon fennel ' +
    'ferret fig flamingo fossil garlic gazelle geyser ginger giraffe glacier goose granite guitar hamster ' +
    'harbor hazel hedgehog heron honey iguana island jackal jaguar jasmine kettle kiwi koala ladder lantern ' +
    'lentil leopard lily lobster lotus magnet mammoth marble meadow melon mint monsoon moose nectar nutmeg ' +
    'oasis octopus olive onion otter oyster panda papaya parrot peach pebble pelican pepper pigeon plum ' +
    'pumpkin quartz quince rabbit radish raven saffron salmon sparrow spinach squid tulip turnip walnut ' +
    'trumpet violin walrus willow yak zebra zinnia zucchini').split(' ');
  const style = document.createElement('style');
  style.textContent = '#form { margin: 6px 4px; } #sel { font-size: 11px; min-width: 90px; } #subbtn { display: block; margin-top: 8px; }';
  document.head.appendChild(style);

  QWEB.defineTask({
    setup: function (rng, area) {
      const opts = rng.sample(WORDS, rng.int(5, 16));
      const target = rng.choice(opts);
      const form = document.createElement('div');
      form.id = 'form';
      form.style.marginTop = rng.int(2, 50) + 'px';
      form.style.marginLeft = rng.int(2, 40) + 'px';
      const sel = document.createElement('select');
      sel.id = 'sel';
      for (const w of opts) {
        const o = document.createElement('option');
        o.value = w;
        o.textContent = w;
        sel.appendChild(o);
      }
      sel.selectedIndex = -1; // nothing chosen until the agent picks an option
      const btn = document.createElement('button');
      btn.id = 'subbtn';
      btn.textContent = 'Submit';
      btn.addEventListener('click', function () { QWEB.finish(); });
      form.appendChild(sel);
      form.appendChild(btn);
      area.appendChild(form);
      return { fields: [['target', target]], utterance: 'Select ' + target + ' from the list and click Submit.' };
    },
    goal: function () {
      return [{ selector: '#sel', check: 'value', equals: QWEB.fieldValue('target'), field: 'target' }];
    },
    oracleStep: function () { return { kind: 'type', element: document.getElementById('sel'), field: 'target' }; },
    oracleFinish: function () { return { kind: 'click', element: document.getElementById('subbtn') }; },
  });
})();
