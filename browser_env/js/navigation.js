// qweb driver, part: the page's navigations. browser_env.browser.driver_script joins the parts
// into driver.js's one function scope, so names are shared with the other parts.
//
  // Leaving the task page (a real link, a form submit, a new window, location=, a meta
  // refresh) ends the episode. The click and submit listeners run last, after the page's
  // own handlers; the sandbox keeps the document where it is (the navigation is cancelled
  // here, or answered 204 by the request route), so only the environment loads pages.
  let navigating = null;
  function noteNavigation(what) {
    if (episodes === 0) { if (loadNavigation === null) loadNavigation = what; } else if (navigating === null) navigating = what;
  }
  function withoutHash(href) { const i = strIndexOf(href, '#'); return i < 0 ? href : strSlice(href, 0, i); }
  const isTop = window.top === window;
  addListener(window, 'click', function (ev) {
    if (ev.defaultPrevented || !ev.target || !ev.target.closest) return;
    const a = closest(ev.target, 'a[href]');
    if (!a) return;
    const to = urlHref(new URLCtor(getAttr(a, 'href'), location.href));
    if (a.target && a.target !== '_self') noteNavigation('link opens a new window: ' + to);
    else if (withoutHash(to) !== withoutHash(location.href)) noteNavigation('link to ' + to);
  }, false);
  addListener(window, 'submit', function (ev) { if (!ev.defaultPrevented) noteNavigation('form submitted'); }, false);
  window.open = function (url) { noteNavigation('window.open(' + toStr(url) + ')'); return null; };
  // form.submit() fires no submit event.
  HTMLFormElement.prototype.submit = function () {
    if (isTop) noteNavigation('form.submit()');
    return apply(formSubmit, this, arguments);
  };
  const nav = isTop ? window.navigation : null;
  if (nav) {
    addListener(nav, 'navigate', function (ev) {
      if (ev.destination.sameDocument) return;
      if (ev.cancelable) preventDefault(ev);
      noteNavigation('navigation to ' + ev.destination.url);
    }, false);
    // A step through history to another document cannot be cancelled (and one to about:blank
    // makes no request); such steps are refused here. Same-document ones (pushState) go ahead.
    const entries = uncurry(Navigation.prototype.entries);
    const currentEntry = uncurry(getOwnPropertyDescriptor(Navigation.prototype, 'currentEntry').get);
    const leaves = function (delta) {
      const list = entries(nav);
      const cur = currentEntry(nav);
      const i = (cur ? cur.index : -1) + delta;
      return delta !== 0 && (i < 0 || i >= list.length || !list[i].sameDocument);
    };
    // What a refused navigation.back() or traverseTo() returns: promises that never settle
    // (a rejected one would surface as the page's own error).
    const PromiseCtor = Promise;
    const refused = function (who) {
      const never = function () { return new PromiseCtor(function () {}); };
      return who === 'history' ? undefined : { committed: never(), finished: never() };
    };
    const guard = function (proto, name, delta, who) {
      const original = proto[name];
      proto[name] = function () {
        const d = delta === null ? +arguments[0] || 0 : delta;
        if (!leaves(d)) return apply(original, this, arguments);
        noteNavigation(who + '.' + name + '(' + (delta === null ? d : '') + ')');
        return refused(who);
      };
    };
    guard(History.prototype, 'back', -1, 'history');
    guard(History.prototype, 'forward', 1, 'history');
    guard(History.prototype, 'go', null, 'history');
    guard(Navigation.prototype, 'back', -1, 'navigation');
    guard(Navigation.prototype, 'forward', 1, 'navigation');
    const traverseTo = Navigation.prototype.traverseTo;
    Navigation.prototype.traverseTo = function (key) {
      const list = entries(nav);
      for (let i = 0; i < list.length; i++) if (list[i].key === key && list[i].sameDocument) return apply(traverseTo, this, arguments);
      noteNavigation('navigation.traverseTo()');
      return refused('navigation');
    };
  }
