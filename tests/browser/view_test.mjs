// The pages of `passim view` in a real browser (Debian's chromium, headless, software
// WebGL), driven by playwright-core: each page loads from file:// with no console error
// and no network request, draws the robot, shows different pictures at #t=2 and #t=20,
// and the slider moves the robot. Run by run.sh, which installs what it needs:
//
//   node view_test.mjs [--screenshot FILE] PAGE.html...
//
// (the screenshot is of the first page at #t=12&layout=side). Prints one line per check and
// "N passed, N failed"; exits 1 when a check failed.
import { chromium } from 'playwright-core';
import { pathToFileURL } from 'node:url';

const args = process.argv.slice(2);
let screenshot = null;
const pages = [];
for (let i = 0; i < args.length; i++) {
  if (args[i] === '--screenshot') screenshot = args[++i];
  else pages.push(args[i]);
}
if (!pages.length) {
  console.error('usage: node view_test.mjs [--screenshot FILE] PAGE.html...');
  process.exit(2);
}

let passed = 0;
let failed = 0;
function check(name, ok, detail = '') {
  console.log(`${ok ? 'ok' : 'FAILED'}: ${name}${detail ? ` (${detail})` : ''}`);
  if (ok) passed++; else failed++;
}

// The picture, scaled down to 320 × 180, as RGBA bytes, after two more frames drawn.
const grab = (page) => page.evaluate(() => new Promise((resolve) => {
  requestAnimationFrame(() => requestAnimationFrame(() => {
    const c = document.querySelector('#view canvas');
    const o = document.createElement('canvas');
    o.width = 320;
    o.height = 180;
    const x = o.getContext('2d');
    x.drawImage(c, 0, 0, o.width, o.height);
    resolve(Array.from(x.getImageData(0, 0, o.width, o.height).data));
  }));
}));

// How many pixels differ by more than 24 in some channel.
function differing(a, b) {
  let n = 0;
  for (let i = 0; i < a.length; i += 4) {
    if (Math.abs(a[i] - b[i]) > 24 || Math.abs(a[i + 1] - b[i + 1]) > 24 || Math.abs(a[i + 2] - b[i + 2]) > 24) n++;
  }
  return n;
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--ignore-gpu-blocklist', '--no-sandbox'],
});
try {
  for (const [k, file] of pages.entries()) {
    const url = pathToFileURL(file).href;
    const name = file;
    const page = await browser.newPage({ viewport: { width: 1280, height: 720 } });
    const errors = [];
    const requests = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(String(e)));
    page.on('request', (r) => { if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) requests.push(r.url()); });
    const open = async (hash) => {
      await page.goto(`${url}${hash}`);
      await page.waitForFunction(() => window.passimView && window.passimView.ready, null, { timeout: 60000 });
    };

    await open('#t=2');
    const at2 = await grab(page);
    const t2 = await page.evaluate(() => window.passimView.time());
    check(`${name}: #t=2 shows t = 2 s`, Math.abs(t2 - 2) < 0.05, `t = ${t2}`);
    // The same view with every run and the ghost hidden: the empty scene.
    await page.evaluate(() => {
      for (const c of document.querySelectorAll('#runs input')) { c.checked = false; c.dispatchEvent(new Event('change')); }
      const g = document.getElementById('ghost');
      g.checked = false;
      g.dispatchEvent(new Event('change'));
    });
    const empty = await grab(page);
    const robot = differing(at2, empty);
    check(`${name}: the robot is drawn`, robot > 200, `${robot} pixels differ from the empty scene`);

    await open('#t=20');
    await page.reload();
    await page.waitForFunction(() => window.passimView && window.passimView.ready, null, { timeout: 60000 });
    const at20 = await grab(page);
    const t20 = await page.evaluate(() => window.passimView.time());
    const moved = differing(at2, at20);
    check(`${name}: #t=20 differs from #t=2`, Math.abs(t20 - 20) < 0.05 && moved > 200, `t = ${t20}, ${moved} pixels differ`);

    // The slider: to frame 0, by an input event as a user's drag sends it.
    await page.evaluate(() => {
      const s = document.getElementById('slider');
      s.value = '0';
      s.dispatchEvent(new Event('input'));
    });
    const at0 = await grab(page);
    const frame0 = await page.evaluate(() => window.passimView.frame());
    const slid = differing(at20, at0);
    check(`${name}: the slider moves the robot`, frame0 === 0 && slid > 200, `frame ${frame0}, ${slid} pixels differ`);

    if (k === 0 && screenshot) {
      await page.goto(`${url}#t=12&layout=side`);
      await page.reload();
      await page.waitForFunction(() => window.passimView && window.passimView.ready, null, { timeout: 60000 });
      await grab(page);
      await page.screenshot({ path: screenshot });
      console.log(`wrote ${screenshot}`);
    }
    check(`${name}: no console error`, errors.length === 0, errors.slice(0, 3).join(' | '));
    check(`${name}: no network request`, requests.length === 0, requests.slice(0, 3).join(' '));
    await page.close();
  }
} finally {
  await browser.close();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
