// For scripts/bench-dashboard.sh: opens the dashboard at URL in headless
// Chromium and keeps it open for SECONDS while the page polls the server at
// its own rate, then prints one JSON line with how many state and trace
// requests the page made (the proof that a client was polling).
//
//   node tests/browser/lib/hold_dashboard_open.mjs URL SECONDS
import { launchChromium } from './browser.mjs';

const [url, secondsText] = process.argv.slice(2);
const seconds = Number(secondsText);
if (!url || !Number.isFinite(seconds) || seconds <= 0) {
  console.error('usage: hold_dashboard_open.mjs URL SECONDS');
  process.exit(2);
}

const browser = await launchChromium();
try {
  const page = await browser.newPage();
  const counts = { state: 0, trace: 0, other: 0 };
  page.on('request', (request) => {
    const path = new URL(request.url()).pathname;
    if (path === '/api/state') counts.state += 1;
    else if (path === '/api/trace') counts.trace += 1;
    else counts.other += 1;
  });
  await page.goto(url);
  await page.waitForTimeout(seconds * 1000);
  console.log(JSON.stringify({ seconds, state_requests: counts.state,
    trace_requests: counts.trace, state_rate_hz: counts.state / seconds }));
} finally {
  await browser.close();
}
