// form-signup: a procedurally varied sign-up form (form family "sign-up", see form-common.js).
// Instruction: name, email, username, password. Half the pages also ask to confirm the
// password (a second box that must hold the same password). Success iff the main form's
// submit is clicked while every box holds its value.
(function () {
  const q = function (s) { return '"' + s + '"'; };
  QWEB_FORMS.defineFamily({
    formId: 'signup', submitId: 'signup-button', legends: ['About you', 'Account', 'Your details'],
    fields: [
      { key: 'name', kind: 'input', types: ['text'], make: 'name',
        labels: ['Full name', 'Name', 'Your name', 'First and last name', 'Full legal name'],
        ids: ['name', 'fullname', 'full-name', 'your-name'], hints: ['Jane Doe', 'As on your ID'] },
      { key: 'email', kind: 'input', types: ['email', 'text'], make: 'email',
        labels: ['Email', 'E-mail', 'Email address', 'E-mail address', 'Your email'],
        ids: ['email', 'mail', 'email-address', 'user-email'], hints: ['you@example.com', 'name@domain.com'] },
      { key: 'username', kind: 'input', types: ['text'], make: 'username',
        labels: ['Username', 'Choose a username', 'User name', 'Nickname', 'Screen name'],
        ids: ['username', 'new-username', 'nick', 'handle', 'login'], hints: ['Letters and digits', 'Pick a name'] },
      { key: 'password', kind: 'input', types: ['password'], make: 'password',
        labels: ['Password', 'Choose a password', 'Create password', 'New password'],
        ids: ['password', 'new-password', 'pass', 'pwd'], hints: ['At least 6 characters'],
        confirm: { p: 0.5, labels: ['Confirm password', 'Repeat password', 'Re-enter password', 'Password again'],
          ids: ['confirm', 'password2', 'confirm-password', 'repeat-pass'] } },
    ],
    maxOptional: 1,
    optional: [
      { kind: 'input', types: ['tel', 'text'], labels: ['Phone (optional)', 'Mobile number'], ids: ['phone', 'mobile'] },
      { kind: 'input', types: ['text'], labels: ['Referral code', 'Company (optional)'], ids: ['referral', 'company'] },
    ],
    titles: ['Create an account', 'Sign up', 'Join us', 'Register', 'New account', 'Get started'],
    submits: ['Sign up', 'Register', 'Create account', 'Join now', 'Submit', 'Get started', 'Continue'],
    checks: ['I agree to the terms', 'Send me offers', 'Subscribe to the newsletter'],
    links: ['Already have an account? Log in', 'Terms', 'Privacy'],
    utterance: function (v, rng) {
      const all = 'name ' + q(v.name) + ', email ' + q(v.email) + ', username ' + q(v.username) +
        ' and password ' + q(v.password);
      return rng.choice(['Sign up with ' + all + '.', 'Create an account: ' + all + '.', 'Register with ' + all + '.']);
    },
  });
})();
