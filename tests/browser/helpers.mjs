// Shared parts of the browser tests: the real bh4-teleop server, Debian's chromium
// driven by playwright-core (from web/node_modules), and a small PNG reader.
import { execFileSync, spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import zlib from 'node:zlib';

const here = path.dirname(fileURLToPath(import.meta.url));
export const kWebDir = path.resolve(here, '../../web');
export const kArtifacts = path.join(here, 'artifacts');
export const kToken = 'browser-test-token-7f3a';
const kChromium = '/usr/bin/chromium';
const kChromiumArgs = ['--headless=new', '--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
  '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
  '--disable-quic'];

/** The server binary: $BH4_TELEOP_BIN, else build/bin/bh4-teleop. Throws if missing. */
export function ServerBinary() {
  const binary = process.env.BH4_TELEOP_BIN || path.resolve(kWebDir, '../build/bin/bh4-teleop');
  if (!fs.existsSync(binary)) {
    throw new Error(`bh4-teleop binary not found at ${binary}: build it (scripts/build) or set BH4_TELEOP_BIN`);
  }
  return binary;
}

/**
 * BH4_BROWSER_TLS_DIR (scripts/test's second run of the suite): a directory holding cert.pem
 * and key.pem from `bh4-teleop cert --host 127.0.0.1`. Every server then serves https:// and
 * wss:// with them (unless a test passes its own --tls-cert), and every browser trusts the
 * certificate through its own NSS store (Node through NODE_EXTRA_CA_CERTS, set by the script).
 */
const kTlsDir = process.env.BH4_BROWSER_TLS_DIR || '';
export const kTls = kTlsDir !== '';

/** A HOME whose NSS store trusts the run's certificate (made once). */
function TlsHome() {
  const home = path.join(kTlsDir, 'home');
  const nssdb = path.join(home, '.pki', 'nssdb');
  if (!fs.existsSync(path.join(nssdb, 'cert9.db'))) {
    fs.mkdirSync(nssdb, { recursive: true });
    execFileSync('certutil', ['-d', `sql:${nssdb}`, '-N', '--empty-password']);
    execFileSync('certutil', ['-d', `sql:${nssdb}`, '-A', '-t', 'P,,', '-n', 'bh4-teleop', '-i', path.join(kTlsDir, 'cert.pem')]);
  }
  return home;
}

/** The WebSocket URL of a server from StartServer: ws:// or wss:// as it serves. */
export function WsUrl(server, pathAndQuery = '/ws') {
  return server.origin.replace(/^http/, 'ws') + pathAndQuery;
}

/**
 * Starts `bh4-teleop serve --port PORT --token TOKEN ...extra` and resolves once it printed
 * its URL: {process, origin, port, url (observer), operatorUrl, output(), Stop()}.
 */
export function StartServer({ port = 0, token = kToken, extra = [], timeoutMs = 20000 } = {}) {
  const binary = ServerBinary();
  if (kTls && !extra.includes('--tls-cert'))
    extra = [...extra, '--tls-cert', path.join(kTlsDir, 'cert.pem'), '--tls-key', path.join(kTlsDir, 'key.pem')];
  const child = spawn(binary, ['serve', '--port', String(port), '--token', token, ...extra],
    { stdio: ['ignore', 'pipe', 'pipe'] });
  let output = '';
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => {
      child.kill('SIGKILL');
      reject(new Error(`server printed no URL within ${timeoutMs} ms; output:\n${output}`));
    }, timeoutMs);
    const OnData = (chunk) => {
      output += chunk.toString();
      const match = output.match(/(https?):\/\/(127\.0\.0\.1|localhost|\[::1\]):(\d+)/);
      if (!match) return;
      clearTimeout(timer);
      if (kTls && match[1] !== 'https') {
        child.kill('SIGKILL');
        reject(new Error(`BH4_BROWSER_TLS_DIR is set but the server serves ${match[1]}://; output:\n${output}`));
        return;
      }
      const origin = `${match[1]}://${match[2]}:${match[3]}`;
      resolve({
        process: child,
        origin,
        port: Number(match[3]),
        url: `${origin}/`,
        operatorUrl: `${origin}/#token=${encodeURIComponent(token)}`,
        output: () => output,
        Stop: () => StopProcess(child),
      });
    };
    child.stdout.on('data', OnData);
    child.stderr.on('data', OnData);
    child.on('exit', (code, signal) => {
      clearTimeout(timer);
      reject(new Error(`server exited (${code ?? signal}) before printing its URL; output:\n${output}`));
    });
  });
}

/** Stops a child process (SIGTERM, then SIGKILL after 5 s); resolves when it is gone. */
export function StopProcess(child) {
  if (child.exitCode !== null || child.signalCode !== null) return Promise.resolve();
  return new Promise((resolve) => {
    const kill = setTimeout(() => child.kill('SIGKILL'), 5000);
    child.once('exit', () => { clearTimeout(kill); resolve(); });
    child.kill('SIGTERM');
  });
}

/**
 * Launches Debian's chromium through playwright-core (never a downloaded browser); `env`
 * (e.g. a HOME whose NSS store trusts a certificate) replaces the process environment;
 * `args` are added to chromium's.
 */
export async function LaunchBrowser({ env, args = [] } = {}) {
  const require = createRequire(path.join(kWebDir, 'package.json'));
  const { chromium } = require('playwright-core');
  if (kTls && !env) env = { ...process.env, HOME: TlsHome() };
  return chromium.launch({ executablePath: kChromium, args: [...kChromiumArgs, ...args], ...(env ? { env } : {}) });
}

/** Opens `url` in a new page; `errors` collects console errors and uncaught exceptions. */
export async function OpenPage(browser, url, { width = 1440, height = 860 } = {}) {
  const page = await browser.newPage({ viewport: { width, height } });
  const errors = [];
  page.on('console', (message) => { if (message.type() === 'error') errors.push(`console: ${message.text()}`); });
  page.on('pageerror', (error) => errors.push(`pageerror: ${error.message}`));
  await page.goto(url, { waitUntil: 'load' });
  return { page, errors };
}

/** Waits until window.__bh4 satisfies `predicate` (a function run in the page). */
export async function WaitForDebug(page, predicate, arg, timeout = 20000) {
  await page.waitForFunction(predicate, arg, { timeout, polling: 100 });
}

/** Saves a screenshot under tests/browser/artifacts/ and returns its path. */
export async function SaveScreenshot(page, name) {
  fs.mkdirSync(kArtifacts, { recursive: true });
  const file = path.join(kArtifacts, name);
  await page.screenshot({ path: file });
  return file;
}

/** Decodes an 8-bit, non-interlaced RGB/RGBA PNG: {width, height, channels, pixels}. */
export function DecodePng(buffer) {
  if (buffer.readUInt32BE(0) !== 0x89504e47) throw new Error('not a PNG');
  let offset = 8;
  let width = 0, height = 0, channels = 0;
  const idat = [];
  while (offset < buffer.length) {
    const length = buffer.readUInt32BE(offset);
    const type = buffer.toString('ascii', offset + 4, offset + 8);
    const data = buffer.subarray(offset + 8, offset + 8 + length);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      const depth = data[8], colour = data[9], interlace = data[12];
      if (depth !== 8 || interlace !== 0 || (colour !== 2 && colour !== 6)) throw new Error('unsupported PNG');
      channels = colour === 6 ? 4 : 3;
    } else if (type === 'IDAT') {
      idat.push(data);
    }
    offset += 12 + length;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const pixels = Buffer.alloc(stride * height);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? pixels[y * stride + x - channels] : 0;
      const b = y > 0 ? pixels[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? pixels[(y - 1) * stride + x - channels] : 0;
      let value = line[x];
      if (filter === 1) value += a;
      else if (filter === 2) value += b;
      else if (filter === 3) value += (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        value += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      pixels[y * stride + x] = value & 0xff;
    }
  }
  return { width, height, channels, pixels };
}

/** Variance of the grey level of a decoded image. */
export function GreyVariance({ pixels, channels }) {
  let sum = 0, sum2 = 0, n = 0;
  for (let i = 0; i < pixels.length; i += channels) {
    const grey = 0.299 * pixels[i] + 0.587 * pixels[i + 1] + 0.114 * pixels[i + 2];
    sum += grey; sum2 += grey * grey; n += 1;
  }
  const mean = sum / n;
  return sum2 / n - mean * mean;
}

/** Polls `fn` (async, returns truthy when done) every `everyMs` until `timeoutMs`. */
export async function Eventually(fn, { timeoutMs = 15000, everyMs = 200, what = 'condition' } = {}) {
  const end = Date.now() + timeoutMs;
  let last;
  while (Date.now() < end) {
    try {
      last = await fn();
      if (last) return last;
    } catch (error) {
      last = error;
    }
    await new Promise((r) => setTimeout(r, everyMs));
  }
  throw new Error(`timed out waiting for ${what} (last: ${last instanceof Error ? last.message : JSON.stringify(last)})`);
}
