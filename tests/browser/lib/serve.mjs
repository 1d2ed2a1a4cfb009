// Starts `gearshift serve` for a browser test and stops it again.
//
// The command prints one line `serve: http://HOST:PORT/?token=... (Ctrl-C
// stops)` once it listens (docs/dashboard.md); startServe() waits for it and
// returns the address. stop() sends SIGINT, as Ctrl-C would, and fails when
// the process does not exit by itself within 10 s (it is killed then). The
// fault dumps of the faults the tests inject go to a folder of their own,
// removed at the stop (`dumpDir` while it runs).
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const START_TIMEOUT_MS = 20000;
const STOP_TIMEOUT_MS = 10000;

export function cliPath() {
  const cli = process.env.GEARSHIFT_CLI;
  if (!cli) throw new Error('GEARSHIFT_CLI is not set (path of the built gearshift binary)');
  return cli;
}

export async function startServe({ token, gearbox = 'c635', extraArgs = [] } = {}) {
  const dumpDir = mkdtempSync(join(tmpdir(), 'gearshift-browser-'));
  const args = ['serve', '--port', '0', '--token', token, '--test-hooks', '--no-realtime',
    '--overrun-limit', '0', '--stall-limit', '0', '--fault-dump', join(dumpDir, 'fault.csv'),
    '--gearbox', gearbox, ...extraArgs];
  const child = spawn(cliPath(), args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let stdout = '';
  let stderr = '';
  child.stdout.setEncoding('utf8');
  child.stderr.setEncoding('utf8');
  child.stderr.on('data', (chunk) => { stderr += chunk; });

  const exited = new Promise((resolve) => {
    child.on('exit', (code, signal) => resolve({ code, signal }));
  });

  const url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => {
      reject(new Error(`gearshift serve printed no "serve: http://..." line within ` +
        `${START_TIMEOUT_MS} ms\nstdout: ${stdout}\nstderr: ${stderr}`));
    }, START_TIMEOUT_MS);
    child.stdout.on('data', (chunk) => {
      stdout += chunk;
      const m = stdout.match(/serve: (http:\/\/\S+)[^\n]*\n/);  // the whole line, not a torn chunk
      if (m) {
        clearTimeout(timer);
        resolve(new URL(m[1]));
      }
    });
    child.on('error', (err) => {
      clearTimeout(timer);
      reject(err);
    });
    exited.then(({ code, signal }) => {
      clearTimeout(timer);
      rmSync(dumpDir, { recursive: true, force: true });
      reject(new Error(`gearshift serve exited before listening (code ${code}, signal ${signal})` +
        `\nstdout: ${stdout}\nstderr: ${stderr}`));
    });
  });

  const origin = url.origin;
  return {
    origin,
    token,
    printedToken: url.searchParams.get('token'),
    pageUrl: (withToken = true) => (withToken ? `${origin}/?token=${encodeURIComponent(token)}` : `${origin}/`),
    output: () => ({ stdout, stderr }),
    dumpDir,
    async stop() {
      try {
        return await stopChild();
      } finally {
        rmSync(dumpDir, { recursive: true, force: true });
      }
    },
  };

  async function stopChild() {
    if (child.exitCode !== null || child.signalCode !== null) {
      throw new Error(`gearshift serve had already exited (code ${child.exitCode}, ` +
        `signal ${child.signalCode})\nstderr: ${stderr}`);
    }
    child.kill('SIGINT');
    let timer;
    const timedOut = new Promise((resolve) => {
      timer = setTimeout(() => resolve(null), STOP_TIMEOUT_MS);
    });
    const result = await Promise.race([exited, timedOut]);
    clearTimeout(timer);
    if (result === null) {
      child.kill('SIGKILL');
      await exited;
      throw new Error(`gearshift serve did not exit within ${STOP_TIMEOUT_MS} ms of SIGINT`);
    }
    return { ...result, stdout, stderr };
  }
}

// A write through the HTTP API, as a script (not the page) would send it.
export async function postJson(origin, path, body, token) {
  const headers = { 'Content-Type': 'application/json' };
  if (token !== undefined) headers['X-Gearshift-Token'] = token;
  const res = await fetch(origin + path, { method: 'POST', headers, body: JSON.stringify(body) });
  let doc = null;
  try {
    doc = await res.json();
  } catch (_) {
    doc = null;
  }
  return { status: res.status, body: doc };
}

export async function getJson(origin, path) {
  const res = await fetch(origin + path);
  if (!res.ok) throw new Error(`GET ${path}: HTTP ${res.status}`);
  return res.json();
}
