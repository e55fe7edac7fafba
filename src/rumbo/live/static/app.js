// rumbo live: the page. It reads the server's WebSocket stream (hello, points, fit, status,
// reset), draws it (views.js, map.js) and calls the server's actions. It loads nothing from
// anywhere but this server.
import { Views } from './views.js';
import { CoverageMap } from './map.js';

const $ = (id) => document.getElementById(id);
const views = new Views($('raw-view'), $('cal-view'));
const map = new CoverageMap($('coverage-map'));
const state = { hello: null, fit: null, status: null, count: 0, segment: null, frames: 0, drawn: 0 };
window.rumbo = state; // for the tests and the benchmark: what the page has received and drawn
window.rumboViews = views;

function text(element, value) { if (element.textContent !== value) element.textContent = value; }

function list(element, items, empty, render) {
  element.replaceChildren();
  if (!items.length) {
    const li = document.createElement('li'); li.className = 'muted'; li.textContent = empty; element.append(li);
    return;
  }
  for (const item of items) element.append(render(item));
}

function item(textValue, title) {
  const li = document.createElement('li');
  li.textContent = textValue;
  if (title) li.title = title;
  return li;
}

function onHello(hello) {
  state.hello = hello;
  text($('description'), hello.description);
  text($('raw-units'), hello.units[0]);
  text($('command'), hello.command);
  views.setCells(hello.cells);
  map.setCells(hello.cells);
  const exports = $('exports');
  exports.replaceChildren();
  for (const name of hello.exports) {
    const button = document.createElement('button');
    button.type = 'button'; button.id = `export-${name}`; button.className = 'secondary';
    button.textContent = `Export ${name}`;
    button.addEventListener('click', () => act(`/api/export/${name}`, {}, (reply) => {
      showSaved(`wrote ${reply.file}`, reply.file);
      const pre = $('export-text'); pre.hidden = false; pre.textContent = reply.text;
    }));
    exports.append(button);
  }
  $('send').hidden = !hello.can_send;
}

function onReset(message) {
  state.segment = message.segment; state.count = 0; state.fit = null;
  views.reset();
  map.setCounts(null);
}

function onPoints(message) {
  const values = Float32Array.from(message.values);
  views.addPoints(message.start, values);
  state.count = views.count;
  text($('count'), String(state.count)); $('count').dataset.value = String(state.count);
  if (views.calibration) map.setDirection(views.calibrated(views.count - 1));
}

function onFit(fit) {
  state.fit = fit;
  text($('fit-error'), fit.error || '');
  if (!fit.calibration) return;
  views.setFit(fit);
  const verdict = $('verdict');
  verdict.className = `verdict ${fit.verdict}`; text(verdict, fit.verdict);
  const fraction = fit.coverage.fraction;
  text($('coverage'), `${Math.round(100 * fraction)}%`); $('coverage').dataset.value = String(fraction);
  map.setCounts(fit.coverage.counts);
  const body = $('numbers').tBodies[0];
  body.replaceChildren();
  for (const row of fit.numbers) {
    const tr = document.createElement('tr'); tr.title = row.meaning;
    const name = document.createElement('td'); name.textContent = row.label;
    const value = document.createElement('td'); value.className = 'value'; value.textContent = row.text;
    const grade = document.createElement('td'); grade.className = row.verdict; grade.textContent = row.verdict;
    tr.append(name, value, grade); body.append(tr);
  }
  list($('warnings'), fit.warnings, 'none', (w) => item(w));
  list($('disturbances'), fit.disturbances, 'none', (d) => item(`${d.kind}: ${d.message}`));
  list($('turns'), fit.turns, 'every cell has samples: keep turning slowly, or save', (t) => {
    const li = item(`${t.words} — ${t.empty_cells} empty cell${t.empty_cells === 1 ? '' : 's'} near it`, t.advice);
    const advice = document.createElement('div'); advice.className = 'small muted'; advice.textContent = t.advice;
    li.append(advice);
    return li;
  });
  const missing = $('missing');
  missing.replaceChildren();
  for (const m of fit.missing) missing.append(Object.assign(document.createElement('p'), { className: 'small', textContent: `Few samples with ${m.words}: ${m.advice}.` }));
  const alignment = fit.alignment;
  $('alignment-box').hidden = !alignment;
  $('aligned-label').hidden = !(alignment && alignment.ok);
  if (alignment) { text($('alignment'), (alignment.ok ? 'ready: ' : 'not yet: ') + alignment.message); $('alignment').className = alignment.ok ? '' : 'muted'; }
}

function onStatus(status) {
  state.status = status;
  const source = status.source;
  const pill = $('source-state');
  text(pill, source.state + (source.message ? `: ${source.message}` : ''));
  pill.className = `pill ${source.state === 'streaming' ? 'ok' : (source.state === 'failed' || source.state === 'waiting') ? 'bad' : ''}`;
  text($('rate'), String(status.rate_hz));
  list($('files'), [status.csv.split('/').pop(), ...status.files.filter((f) => f !== status.csv.split('/').pop())], '', (name) => {
    const li = document.createElement('li');
    if (status.files.includes(name)) {
      const a = document.createElement('a'); a.href = `/files/${encodeURIComponent(name)}`; a.textContent = name; li.append(a);
    } else li.textContent = `${name} (recording)`;
    return li;
  });
  list($('log'), status.log.slice().reverse(), '', (line) => item(line));
}

function showSaved(message, file) {
  const saved = $('saved');
  saved.className = '';
  saved.replaceChildren(document.createTextNode(message + ' '));
  if (file) {
    const a = document.createElement('a'); a.href = `/files/${encodeURIComponent(file)}`; a.textContent = 'download';
    saved.append(a);
  }
}

async function act(url, body, done) {
  try {
    const response = await fetch(url, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body) });
    const reply = await response.json();
    if (!reply.ok) { showSaved(`refused: ${reply.message}`); $('saved').className = 'poor'; return; }
    done(reply);
  } catch (error) {
    showSaved(`the server did not answer: ${error}`);
  }
}

$('save').addEventListener('click', () => act('/api/save', { aligned: $('aligned').checked }, (reply) => {
  showSaved(`saved ${reply.file}: ${reply.rows} samples, ${reply.verdict} (same as: ${reply.command})`, reply.file);
  $('saved').dataset.file = reply.file;
}));
$('send').addEventListener('click', () => act('/api/send', {}, (reply) => showSaved(`sent ${reply.bytes} bytes to the board`)));
$('stop').addEventListener('click', () => act('/api/stop', {}, () => showSaved('source stopped; the session is kept')));
$('reset').addEventListener('click', () => act('/api/reset', {}, (reply) => showSaved(`new segment: ${reply.csv}`)));

const handlers = { hello: onHello, reset: onReset, points: onPoints, fit: onFit, status: onStatus };

function connect() {
  const socket = new WebSocket(`${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/ws`);
  socket.addEventListener('open', () => { text($('connection'), 'connected'); $('connection').className = 'pill ok'; });
  socket.addEventListener('message', (event) => {
    const message = JSON.parse(event.data);
    const handle = handlers[message.type];
    if (handle) handle(message);
  });
  socket.addEventListener('close', () => {
    text($('connection'), 'disconnected: reconnecting…'); $('connection').className = 'pill bad';
    setTimeout(connect, 1000);
  });
}

function frame() {
  state.frames += 1; // animation frames the page got
  state.drawn += views.render(); // views drawn in them (0 when nothing changed)
  requestAnimationFrame(frame);
}

connect();
requestAnimationFrame(frame);
