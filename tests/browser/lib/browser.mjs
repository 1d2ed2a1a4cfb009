// Debian's Chromium, headless, driven by playwright-core (no browser download),
// with every request that would leave the loopback address blocked and recorded.
import { chromium } from 'playwright-core';

export async function launchChromium() {
  return chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--disable-background-networking', '--disable-component-update',
      '--no-first-run', '--disable-sync'],
  });
}

function isLoopback(url) {
  return (url.protocol === 'http:' || url.protocol === 'ws:') && url.hostname === '127.0.0.1';
}

// A context whose pages may talk to 127.0.0.1 only. `offLoopback` lists every
// request that tried to go elsewhere (each was aborted).
export async function loopbackOnlyContext(browser, options = {}) {
  const context = await browser.newContext({
    viewport: { width: 1440, height: 1000 },
    serviceWorkers: 'block',
    ...options,
  });
  const offLoopback = [];
  await context.route((url) => !isLoopback(url), (route) => {
    offLoopback.push(route.request().url());
    return route.abort('blockedbyclient');
  });
  // Requests the router does not see (e.g. a failed DNS look-up) still show up here.
  context.on('request', (request) => {
    const url = new URL(request.url());
    if (url.protocol !== 'data:' && url.protocol !== 'about:' && !isLoopback(url) &&
        !offLoopback.includes(request.url())) {
      offLoopback.push(request.url());
    }
  });
  return { context, offLoopback };
}
