// Shared word lists for qweb task pages (our own lists, loaded by a <script> tag).
//   QWEB_WORDS:     short common English words (button labels, links, filler text).
//   QWEB_USERNAMES: first names used as login user names.
window.QWEB_WORDS = [
  'able', 'acid', 'aged', 'also', 'area', 'army', 'away', 'baby', 'back', 'ball',
  'band', 'bank', 'base', 'bath', 'bear', 'beat', 'bell', 'best', 'bird', 'blow',
  'blue', 'boat', 'body', 'bone', 'book', 'born', 'both', 'bowl', 'bulk', 'burn',
  'busy', 'cake', 'call', 'calm', 'camp', 'card', 'care', 'case', 'cash', 'cast',
  'cell', 'chip', 'city', 'club', 'coal', 'coat', 'code', 'cold', 'cook', 'cool',
  'copy', 'corn', 'cost', 'crew', 'crop', 'dark', 'data', 'date', 'dawn', 'deal',
  'dear', 'deep', 'desk', 'diet', 'disk', 'door', 'down', 'draw', 'drop', 'drum',
  'duck', 'dust', 'duty', 'east', 'easy', 'edge', 'else', 'even', 'ever', 'face',
  'fact', 'fair', 'fall', 'farm', 'fast', 'fear', 'feel', 'file', 'fill', 'film',
  'find', 'fine', 'fire', 'firm', 'fish', 'flat', 'flow', 'food', 'foot', 'form',
  'free', 'fuel', 'full', 'fund', 'gain', 'game', 'gate', 'gift', 'girl', 'glad',
  'goal', 'gold', 'golf', 'good', 'gray', 'grow', 'hair', 'half', 'hall', 'hand',
  'hard', 'head', 'hear', 'heat', 'help', 'hero', 'high', 'hill', 'hold', 'hole',
  'home', 'hope', 'host', 'hour', 'huge', 'idea', 'iron', 'item', 'jazz', 'join',
  'jump', 'keen', 'keep', 'kind', 'king', 'lake', 'lamp', 'land', 'last', 'late',
  'lead', 'leaf', 'left', 'life', 'lift', 'line', 'lion', 'list', 'live', 'long',
  'loud', 'love', 'luck', 'mail', 'main', 'male', 'mark', 'meal', 'milk', 'mind',
  'mine', 'miss', 'moon', 'nose', 'note', 'open', 'park', 'pink', 'rain', 'rock',
  'rose', 'salt', 'sand', 'ship', 'snow', 'soft', 'song', 'star', 'tall', 'tree',
];
window.QWEB_USERNAMES = [
  'aaron', 'abby', 'adam', 'adele', 'alex', 'alice', 'amir', 'anna', 'arlo', 'asha',
  'ben', 'bianca', 'boris', 'brad', 'bruno', 'carla', 'carmen', 'cecil', 'chen', 'chloe',
  'clara', 'dana', 'dante', 'deb', 'diego', 'dora', 'duncan', 'eddie', 'elena', 'eli',
  'elsa', 'emil', 'enzo', 'erin', 'eva', 'fabian', 'faye', 'felix', 'fiona', 'frank',
  'gabe', 'gemma', 'gina', 'glen', 'greta', 'hana', 'hank', 'harvey', 'hugo', 'ida',
  'igor', 'ines', 'iris', 'ivan', 'jack', 'jade', 'jamal', 'jana', 'joel', 'josie',
  'juan', 'kai', 'karen', 'kate', 'keith', 'kira', 'kurt', 'lana', 'leo', 'lena',
  'lila', 'lou', 'luca', 'lydia', 'mara', 'marco', 'maya', 'mia', 'milo', 'nadia',
  'nate', 'neil', 'nina', 'noah', 'nora', 'olga', 'omar', 'oscar', 'owen', 'paula',
  'pedro', 'pia', 'quinn', 'raj', 'rhea', 'rosa', 'ruben', 'ruth', 'sami', 'sara',
  'sean', 'sofia', 'tara', 'theo', 'tina', 'toby', 'uma', 'vera', 'vince', 'wade',
  'wendy', 'xena', 'yara', 'yusuf', 'zack', 'zoe',
];
