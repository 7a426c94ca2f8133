// config/examples/console.yaml as shipped, made to run here: its store filled from
// moon-store.yaml in a fresh directory, its links and its page on free ports, the page's
// port written to a file. Shared by the browser test and the console benchmark.
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';

export const freePort = () => new Promise((resolve, reject) => {
  const s = net.createServer();
  s.once('error', reject);
  s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => resolve(p)); });
});

/// Returns { dir, graphFile, portFile, rcpPort, videoPort }; `edit(text)` may change the
/// graph text further.
export async function prepareConsoleGraph(source, rhrBin, edit = (t) => t) {
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'rhr_console_'));
  const store = path.join(dir, 'moon.sqlite');
  execFileSync(rhrBin, ['store', 'import', '--url', `sqlite:${store}`, '--in',
    path.join(source, 'config/examples/moon-store.yaml')], { stdio: ['ignore', 'ignore', 'inherit'] });
  const rcpPort = await freePort();
  const videoPort = await freePort();
  const portFile = path.join(dir, 'console.port');
  let graph = fs.readFileSync(path.join(source, 'config/examples/console.yaml'), 'utf8');
  const replace = (from, to) => {
    if (!graph.includes(from)) throw new Error(`console.yaml no longer holds '${from}'`);
    graph = graph.split(from).join(to);
  };
  replace('../../var/console-moon.sqlite', store);
  replace('../../models/', path.join(source, 'models') + '/');
  replace('users: users.yaml', `users: ${path.join(source, 'config/examples/users.yaml')}`);
  replace('127.0.0.1:7400', `127.0.0.1:${rcpPort}`);
  replace('127.0.0.1:7401', `127.0.0.1:${videoPort}`);
  replace('port: 8080', `port: 0\n          port_file: ${portFile}`);
  const graphFile = path.join(dir, 'console.yaml');
  fs.writeFileSync(graphFile, edit(graph));
  return { dir, graphFile, portFile, rcpPort, videoPort };
}

/// Waits for the console's port file; throws when `exited()` says rhr run ended first.
export async function waitForPort(portFile, exited, timeoutMs = 60000) {
  const end = Date.now() + timeoutMs;
  while (Date.now() < end) {
    const code = exited();
    if (code !== null) throw new Error(`rhr run exited (${code}) before serving the console`);
    if (fs.existsSync(portFile)) {
      const p = Number(fs.readFileSync(portFile, 'utf8').trim());
      if (p > 0) return p;
    }
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error(`no console port in ${portFile} after ${timeoutMs} ms`);
}
