// social-media-all: a feed of 4-7 posts; each shows a display name, an @handle,
// body text and four action buttons (Reply, Retweet, Like, Share). A button
// toggles on click: class "replied"/"retweeted"/"liked"/"shared" and
// aria-pressed="true" are added and its label becomes Replied/Retweeted/Liked/
// Shared; a second click turns it off again.
// Instruction: 'Click <button> on all posts by @<user> and then click Submit.'
// Fields: `button` (reply, retweet, like or share), `user` (the handle, without @).
// 2 to n-1 of the n posts are by the user, the rest by others (one of them may
// share the user's first name). Submit ends the episode; success iff every post by the
// user has that button on and no other post has it on (other buttons don't matter).
//
// Layout: name, handle, body and the four buttons are all direct children of the
// post. The shallow encoding compares each element with the instruction and
// appends the mean over its siblings (paper section 4.1); with the handle beside
// the buttons, a button "knows" from its siblings whether its post is by the user,
// and the relabelled pressed button no longer matches the `button` value, so
// "the named button of a post by the user, still off" is visible word for word.
(function () {
  const S = window.QWEB_SOCIAL;
  const ACTIONS = ['reply', 'retweet', 'like', 'share'];
  const ON = { reply: 'replied', retweet: 'retweeted', like: 'liked', share: 'shared' };
  const LABEL = { reply: 'Reply', retweet: 'Retweet', like: 'Like', share: 'Share' };
  const LABEL_ON = { reply: 'Replied', retweet: 'Retweeted', like: 'Liked', share: 'Shared' };
  const style = document.createElement('style');
  style.textContent = [
    '#feed { font-size: 11px; line-height: 13px; }',
    '#feed .post { border-bottom: 1px solid #ddd; padding: 2px 3px 1px; }',
    '#feed .name { font-weight: bold; margin-right: 4px; }',
    '#feed .handle { color: #678; }',
    '#feed .body { margin: 1px 0; }',
    '#feed .post button { font-size: 10px; padding: 0 4px; margin: 0 6px 0 0; background: #f4f6f8;',
    '  border: 1px solid #ccd; border-radius: 3px; color: #456; }',
    '#feed button.replied { background: #cde7ff; color: #036; }',
    '#feed button.retweeted { background: #cfc; color: #060; }',
    '#feed button.liked { background: #fcd; color: #a02; }',
    '#feed button.shared { background: #ffe6b3; color: #840; }',
    '#subbtn { margin: 4px 3px; }',
  ].join('\n');
  document.head.appendChild(style);

  let posts = []; // [{id, handle}] in feed order
  const cap = function (w) { return w.charAt(0).toUpperCase() + w.slice(1); };

  function makeUser(rng, first) {
    first = first || rng.choice(S.first);
    return { handle: first + rng.choice(S.suffix), name: cap(first) + ' ' + cap(rng.choice(S.last)) };
  }

  function sentence(rng) {
    const ws = [];
    for (let i = rng.int(4, 9); i > 0; i--) ws.push(rng.choice(S.words));
    return cap(ws.join(' ')) + rng.choice(['.', '.', '!', '?']);
  }

  function toggle(btn, action) {
    const on = !btn.classList.contains(ON[action]);
    btn.classList.toggle(ON[action], on);
    btn.setAttribute('aria-pressed', on ? 'true' : 'false');
    btn.textContent = on ? LABEL_ON[action] : LABEL[action];
  }

  function span(cls, text) {
    const el = document.createElement('span');
    el.className = cls;
    el.textContent = text;
    return el;
  }

  function renderPost(post, i, feed) {
    const div = document.createElement('div');
    div.className = 'post';
    div.id = 'p' + i;
    div.appendChild(span('name', post.user.name));
    div.appendChild(span('handle', '@' + post.user.handle));
    const body = document.createElement('div');
    body.className = 'body';
    body.textContent = post.text;
    div.appendChild(body);
    for (const action of ACTIONS) {
      const b = document.createElement('button');
      b.id = 'p' + i + '-' + action;
      b.className = action;
      b.textContent = LABEL[action];
      b.setAttribute('aria-pressed', 'false');
      b.addEventListener('click', function () { toggle(b, action); });
      div.appendChild(b);
    }
    feed.appendChild(div);
  }

  QWEB.defineTask({
    setup: function (rng, area) {
      // 2 to n-1 posts are by the user (about 60% of them on average): 3-7 clicks.
      const n = rng.int(4, 8);
      const k = rng.int(2, n);
      const action = rng.choice(ACTIONS);
      const target = makeUser(rng);
      // Other authors: distinct handles; sometimes one shares the target's first name.
      const others = [];
      const taken = new Set([target.handle]);
      const first = target.name.split(' ')[0].toLowerCase();
      for (let tries = 0; others.length < n - k && tries < 100; tries++) {
        const u = makeUser(rng, others.length === 0 && rng() < 0.3 ? first : null);
        if (!taken.has(u.handle)) { taken.add(u.handle); others.push(u); }
      }
      // One other author may post twice.
      if (others.length > 1 && rng() < 0.3) others[others.length - 1] = others[0];
      const list = rng.shuffle(others.concat(Array(k).fill(target)));
      const feed = document.createElement('div');
      feed.id = 'feed';
      area.appendChild(feed);
      posts = [];
      list.forEach(function (user, i) {
        renderPost({ user: user, text: sentence(rng) }, i, feed);
        posts.push({ id: 'p' + i + '-' + action, mine: user === target });
      });
      const sub = document.createElement('button');
      sub.id = 'subbtn';
      sub.textContent = 'Submit';
      sub.addEventListener('click', function () { QWEB.finish(); });
      area.appendChild(sub);
      return {
        fields: [['button', action], ['user', target.handle]],
        utterance: 'Click ' + action + ' on all posts by @' + target.handle + ' and then click Submit.',
      };
    },
    goal: function () {
      const cls = ON[QWEB.fieldValue('button')];
      return posts.map(function (p) {
        return p.mine
          ? { selector: '#' + p.id, check: 'class', equals: cls, field: 'user' }
          : { selector: '#' + p.id, check: 'attr', name: 'aria-pressed', equals: 'false', field: 'button' };
      });
    },
    // Either way the fix is one click on that post's button (toggle on / toggle off).
    oracleStep: function (i, item) { return { kind: 'click', element: document.querySelector(item.selector) }; },
    oracleFinish: function () { return { kind: 'click', element: document.getElementById('subbtn') }; },
  });
})();
