// Opens a viewer file written by `sceneflow view` in headless Chromium (puppeteer-core, Debian's chromium) and
// checks the picture: not blank; red (frame t), green (frame t+1) and blue (frame t + flow) pixels where the points
// project; hiding frame t+1 removes the green; the error colouring recolours frame t; hovering a point shows its flow. Any console error, page
// error or network request fails the test.
//
//   node viewer_browser_test.mjs VIEWER.html [--screenshot OUT.png] [--timeout-ms N]
// Exit codes: 0 passed, 1 failed, 77 skipped (no chromium or no node_modules: run scripts/setup.sh).
import { existsSync, statSync, writeFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const SKIP = 77;
const args = process.argv.slice(2);
const option = (name) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : undefined;
};
const file = args[0];
if (!file || !existsSync(file)) {
  console.error(`viewer test: no viewer file '${file ?? ''}'`);
  process.exit(1);
}
const chromium = process.env.CHROMIUM ?? '/usr/bin/chromium';
if (!existsSync(chromium)) {
  console.log(`viewer test: SKIP: no chromium at ${chromium} (scripts/setup.sh installs Debian's chromium)`);
  process.exit(SKIP);
}
let puppeteer;
try {
  puppeteer = (await import('puppeteer-core')).default;
} catch {
  console.log('viewer test: SKIP: puppeteer-core is not installed (scripts/setup.sh runs npm ci)');
  process.exit(SKIP);
}

const timeout = Number(option('--timeout-ms') ?? 40000);
const failures = [];
const fail = (message) => failures.push(message);
const problems = [];

const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-dev-shm-usage',
         '--window-size=1200,800'],
});
const watchdog = setTimeout(() => {
  console.error(`viewer test: FAILED: still running after ${timeout} ms`);
  process.exit(1);
}, timeout);

try {
  const page = await browser.newPage();
  await page.setViewport({ width: 1200, height: 800 });
  page.on('console', (m) => { if (m.type() === 'error') problems.push('console error: ' + m.text()); });
  page.on('pageerror', (e) => problems.push('page error: ' + e.message));
  page.on('requestfailed', (r) => problems.push('request failed: ' + r.url()));
  await page.setRequestInterception(true);
  page.on('request', (r) => {
    const url = r.url();
    if (url.startsWith('file:') || url.startsWith('blob:') || url.startsWith('data:')) {
      r.continue();
    } else {
      problems.push('network request: ' + url);
      r.abort();
    }
  });

  const url = pathToFileURL(resolve(file)).href;
  const started = Date.now();
  await page.goto(url, { waitUntil: 'load' });
  await page.waitForFunction('window.sceneflowViewer && window.sceneflowViewer.ready', { timeout: timeout - 5000 });
  const wallMs = Date.now() - started;
  const timings = await page.evaluate(() => {
    const v = window.sceneflowViewer;
    return { moduleStartMs: v.moduleStartMs, pairLoadedMs: v.pairLoadedMs, firstFrameMs: v.firstFrameMs };
  });
  const firstFrameMs = timings.firstFrameMs;

  const settle = () => page.evaluate(() => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done))));
  // Pixel counts of a screenshot, outside the control panels: how many differ from the background, and how many
  // are red / green / blue inside and outside the box the points project to.
  const analyse = async (png) => page.evaluate(async (b64) => {
    const image = new Image();
    image.src = 'data:image/png;base64,' + b64;
    await image.decode();
    const canvas = document.createElement('canvas');
    canvas.width = image.width;
    canvas.height = image.height;
    const context = canvas.getContext('2d');
    context.drawImage(image, 0, 0);
    const pixels = context.getImageData(0, 0, image.width, image.height).data;
    const panels = ['panel', 'timeline', 'captions'].map((id) => document.getElementById(id))
      .filter((e) => e && e.offsetParent !== null).map((e) => e.getBoundingClientRect());
    const bounds = window.sceneflowViewer.screenBounds();
    const margin = 6;
    const counts = { total: 0, foreground: 0, red: [0, 0], green: [0, 0], blue: [0, 0] };
    for (let y = 0; y < image.height; ++y) {
      for (let x = 0; x < image.width; ++x) {
        if (panels.some((r) => x >= r.left && x < r.right && y >= r.top && y < r.bottom)) continue;
        const i = 4 * (y * image.width + x);
        const r = pixels[i], g = pixels[i + 1], b = pixels[i + 2];
        ++counts.total;
        if (Math.abs(r - 0x16) + Math.abs(g - 0x18) + Math.abs(b - 0x1c) > 24) ++counts.foreground;
        const inside = x >= bounds.left - margin && x <= bounds.right + margin && y >= bounds.top - margin &&
                       y <= bounds.bottom + margin ? 0 : 1;
        if (r > 150 && g < 90 && b < 90) ++counts.red[inside];
        else if (g > 120 && r < 90 && b < 110) ++counts.green[inside];
        else if (b > 180 && r < 60 && g < 160) ++counts.blue[inside];
      }
    }
    return { counts, bounds };
  }, Buffer.from(png).toString('base64'));

  await settle();
  const first = await page.screenshot({ type: 'png' });
  const screenshot = option('--screenshot');
  if (screenshot) writeFileSync(screenshot, first);
  const a = await analyse(first);
  const c = a.counts;
  if (c.foreground < 0.005 * c.total) fail(`blank picture: ${c.foreground} of ${c.total} pixels differ from the background`);
  for (const colour of ['red', 'green', 'blue']) {
    const [inside, outside] = c[colour];
    if (inside < 100) fail(`too few ${colour} pixels where the points are: ${inside}`);
    if (outside > 0.05 * (inside + outside)) fail(`${outside} ${colour} pixels outside the points' box (${inside} inside)`);
  }

  await page.click('#layer-t1');
  await settle();
  const hidden = await analyse(await page.screenshot({ type: 'png' }));
  const greenBefore = c.green[0] + c.green[1], greenAfter = hidden.counts.green[0] + hidden.counts.green[1];
  if (!(greenAfter < 0.2 * greenBefore)) fail(`hiding frame t+1 left ${greenAfter} of ${greenBefore} green pixels`);
  if (hidden.counts.foreground === c.foreground) fail('hiding frame t+1 did not change the picture');
  await page.click('#layer-t1');
  await settle();
  await page.select('#colour-mode', 'error');
  await settle();
  if (Buffer.from(await page.screenshot({ type: 'png' })).equals(Buffer.from(first))) {
    fail('colouring frame t by end-point error did not change the picture');
  }
  await page.select('#colour-mode', 'paper');
  await settle();

  // Hover the frame-t point nearest the middle of the points' box: the tooltip shows its flow.
  const target = await page.evaluate(() => window.sceneflowViewer.nearestScreenPoint());
  if (target) {
    await page.mouse.move(target.x, target.y);
    await page.waitForFunction(() => document.getElementById('tooltip').style.display === 'block', { timeout: 5000 })
      .catch(() => fail(`no tooltip when hovering point ${target.index} at (${target.x}, ${target.y})`));
    const text = await page.evaluate(() => document.getElementById('tooltip').textContent);
    if (!text.includes('point ')) fail(`hover tooltip says '${text}'`);
  } else {
    fail('no frame-t point on screen to hover');
  }

  const size = statSync(file).size;
  console.log(JSON.stringify({ file, bytes: size, firstFrameMs: Math.round(firstFrameMs), moduleStartMs: Math.round(timings.moduleStartMs),
                               pairLoadedMs: Math.round(timings.pairLoadedMs), loadWallMs: wallMs,
                               pixels: { foreground: c.foreground, total: c.total, red: c.red, green: c.green,
                                         blue: c.blue, greenWithoutFrameT1: hidden.counts.green } }));
} catch (e) {
  fail(String(e && e.stack ? e.stack : e));
} finally {
  clearTimeout(watchdog);
  await browser.close();
}
for (const p of problems) fail(p);
if (failures.length) {
  for (const f of failures) console.error('viewer test: FAILED: ' + f);
  process.exit(1);
}
console.log('viewer test: passed');
