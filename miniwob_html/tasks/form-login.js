// form-login: a procedurally varied login form (form family "login", see form-common.js).
// Instruction: username, password. Success iff the main form's submit is clicked while its
// username box holds username and its password box holds password.
(function () {
  const q = function (s) { return '"' + s + '"'; };
  QWEB_FORMS.defineFamily({
    formId: 'login', submitId: 'login-button', legends: ['Account', 'Sign in', 'Your details'],
    fields: [
      { key: 'username', kind: 'input', types: ['text'], make: 'username',
        labels: ['Username', 'User name', 'User ID', 'Login', 'Login name', 'Account name', 'Member ID', 'Your username'],
        ids: ['username', 'user', 'login', 'user-name', 'uid', 'account'], hints: ['Enter your username', 'Your login'] },
      { key: 'password', kind: 'input', types: ['password'], make: 'password',
        labels: ['Password', 'Passcode', 'Pass phrase', 'Your password', 'Secret word', 'PIN or password'],
        ids: ['password', 'pass', 'pwd', 'passwd', 'user-pass'], hints: ['Enter your password', 'Case sensitive'] },
    ],
    titles: ['Sign in', 'Log in', 'Member login', 'Welcome back', 'Account access', 'Log in to your account'],
    submits: ['Log in', 'Login', 'Sign in', 'Continue', 'Submit', 'Enter', 'Go', 'Sign me in'],
    checks: ['Remember me', 'Keep me signed in', 'Stay logged in', 'Show password'],
    links: ['Forgot password?', 'Create an account', 'Sign up', 'Need help signing in?'],
    utterance: function (v, rng) {
      return rng.choice([
        'Log in with the username ' + q(v.username) + ' and the password ' + q(v.password) + '.',
        'Enter the username ' + q(v.username) + ' and the password ' + q(v.password) + ' and sign in.',
        'Sign in as ' + q(v.username) + ' with password ' + q(v.password) + '.',
      ]);
    },
  });
})();
