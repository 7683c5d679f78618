// navigate-tree: a collapsible file tree. Folders open and close on click; a
// folder's contents are display:none until it is opened.
// Instruction: 'Navigate through the file tree. Find and click on the file "<target>".'
// Field `target`: the name of a file (a leaf of the tree), usually 1-2 folders
// deep. Clicking any file name ends the episode; success iff the clicked file
// is the target. Clicking a folder only toggles it (folders cannot be targets,
// since a folder click must not end the episode).
(function () {
  const NAMES = ['Abbey', 'Alfonso', 'Anja', 'Arden', 'Bartle', 'Belinda', 'Benito', 'Brigid', 'Cato',
    'Celeste', 'Clemens', 'Dafne', 'Darnell', 'Delphine', 'Edric', 'Elvira', 'Emeric', 'Fabian', 'Fenna',
    'Gaspard', 'Gilda', 'Greer', 'Halvard', 'Hedda', 'Horace', 'Ilse', 'Imogen', 'Isidor', 'Jarvis',
    'Jolene', 'Juniper', 'Kasimir', 'Kelda', 'Lennart', 'Lorna', 'Lucian', 'Magnus', 'Marisol', 'Mattias',
    'Nelda', 'Norbert', 'Odette', 'Orrin', 'Otis', 'Pascal', 'Perla', 'Quentin', 'Rosalind', 'Rupert',
    'Sabine', 'Severin', 'Sigrid', 'Tamsin', 'Thaddeus', 'Tova', 'Ulric', 'Ursula', 'Valentin', 'Verena',
    'Wilma', 'Wolfgang', 'Xenia', 'Yannick', 'Yvette', 'Zelda', 'Zoltan', 'Agatha', 'Bertram', 'Cosima',
    'Dorian', 'Esme', 'Florian'];

  const style = document.createElement('style');
  style.textContent = [
    '#tree { margin: 2px 0 0 2px; font-size: 11px; line-height: 13px; }',
    '#tree .kids { padding-left: 11px; }',
    '#tree span { cursor: pointer; padding: 0 2px; }',
    '#tree span.folder::before { content: "\\25B8 "; color: #a70; }',
    '#tree span.folder.open::before { content: "\\25BE "; }',
    '#tree span.file::before { content: "\\2022 "; color: #47a; }',
    '#tree span:hover { background: #def; }',
  ].join('\n');
  document.head.appendChild(style);

  let targetId = null;

  // Breadth-first random tree: a few top-level entries, folders get 1-3 children
  // while the node budget lasts, nothing below depth 2 (three levels in all).
  function buildTree(rng, names) {
    const max = rng.int(8, 13);
    let used = 0;
    const roots = [];
    const queue = [];
    const make = function (depth, forceFolder) {
      const node = { name: names[used++], depth: depth, kids: null };
      if (depth < 2 && (forceFolder || rng() < (depth === 0 ? 0.6 : 0.45))) { node.kids = []; queue.push(node); }
      return node;
    };
    const top = rng.int(2, 4);
    for (let i = 0; i < top; i++) roots.push(make(0, i === 0));
    while (queue.length) {
      const folder = queue.shift();
      const k = rng.int(1, 4);
      for (let i = 0; i < k && used < max; i++) folder.kids.push(make(folder.depth + 1, false));
      if (folder.kids.length === 0) folder.kids = null; // out of budget: it becomes a file
    }
    return rng.shuffle(roots);
  }

  function render(nodes, parent, leaves, counter) {
    for (const node of nodes) {
      const row = document.createElement('div');
      row.className = 'node';
      const label = document.createElement('span');
      label.id = 'n' + (counter.n++);
      label.textContent = node.name;
      row.appendChild(label);
      parent.appendChild(row);
      if (node.kids) {
        label.className = 'folder';
        const box = document.createElement('div');
        box.className = 'kids';
        box.style.display = 'none';
        row.appendChild(box);
        render(node.kids, box, leaves, counter);
        label.addEventListener('click', function () {
          const open = box.style.display === 'none';
          box.style.display = open ? 'block' : 'none';
          label.classList.toggle('open', open);
        });
      } else {
        label.className = 'file';
        leaves.push({ id: label.id, name: node.name, depth: node.depth });
        label.addEventListener('click', function () { QWEB.finish(); });
      }
    }
  }

  QWEB.defineTask({
    setup: function (rng, area) {
      const tree = document.createElement('div');
      tree.id = 'tree';
      area.appendChild(tree);
      const leaves = [];
      render(buildTree(rng, rng.shuffle(NAMES)), tree, leaves, { n: 0 });
      const nested = leaves.filter(function (l) { return l.depth > 0; });
      const pick = nested.length && rng() < 0.85 ? rng.choice(nested) : rng.choice(leaves);
      targetId = pick.id;
      return {
        fields: [['target', pick.name]],
        utterance: 'Navigate through the file tree. Find and click on the file "' + pick.name + '".',
      };
    },
    goal: function () {
      return [{ selector: '#' + targetId, check: 'clicked', terminal: true, field: 'target' }];
    },
    oracleStep: function () {
      // Open the outermost closed folder above the target, else click the target.
      const el = document.getElementById(targetId);
      let closed = null;
      for (let p = el.parentElement; p && p.id !== 'tree'; p = p.parentElement) {
        if (p.classList.contains('kids') && p.style.display === 'none') closed = p;
      }
      return { kind: 'click', element: closed ? closed.previousElementSibling : el };
    },
  });
})();
