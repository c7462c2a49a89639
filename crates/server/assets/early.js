// A job page's first two requests, started while the page's modules are still loading: a
// classic script in the page's head, run before any module (they need three rounds of
// requests on the browser's six connections, then their evaluation). The job and its first
// results page are then on their way when the view asks for them; api.js hands the answers
// to those calls (`api`, paths compared exactly, the token too) and drops any it did not use.
//
// Only with a token already stored and no sign-in link in the address (app.js weighs a link
// first), and only for a job's address (an id as the API issues them).

(() => {
  let token;
  try {
    token = localStorage.getItem('rotorsweep.token');
  } catch {
    return;
  }
  const m = location.pathname.match(/^\/jobs\/(0|[1-9][0-9]{0,18})$/);
  if (!token || !m || /(^|[?&#])token=/.test(location.search + location.hash)) return;
  const id = m[1];
  const get = (path) => fetch(path, { headers: { Authorization: `Bearer ${token}` } });
  // As job.js asks for them (its first poll): the job, and results.bin from cursor 0 with
  // PAGE results in the drawing form.
  const paths = [`/api/v1/jobs/${id}`, `/api/v1/jobs/${id}/results.bin?after=0&limit=20000&samples=2`];
  const answers = new Map();
  for (const path of paths) {
    const answer = get(path);
    // Handled here, so that one no view takes is no unhandled rejection.
    answer.catch(() => {});
    answers.set(path, answer);
  }
  window.rotorsweepEarly = { token, at: performance.now(), answers };
})();
