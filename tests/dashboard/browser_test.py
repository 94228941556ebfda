#!/usr/bin/python3
"""The dashboard's pages in headless Chromium (python3-selenium, chromium, chromium-driver).

    browser_test.py --armbench BIN --server BIN --out DIR

Fills a results store with the CLI (a compare at three commits, a small study), serves it with
`armbench-server --http` and checks each page: the rows and numbers the CLI's own summary.json
holds, every chart's canvas drawn (non-blank pixels), zoom re-querying the samples, the console
free of errors, no sideways scrolling at 1280x800 and at phone width; and that
`armbench dashboard` serves the same store. Screenshots go to DIR/screenshots/. Exits 77
(skipped) when Chromium, its driver or selenium is missing.
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys

SKIP = 77


def skip(why):
    print(f"SKIP: {why} (make test installs the [test] packages: chromium chromium-driver "
          "python3-selenium)")
    sys.exit(SKIP)


try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait
except ImportError:
    skip("python3-selenium is not installed")

CHROMIUM = shutil.which("chromium")
DRIVER = shutil.which("chromedriver")
if CHROMIUM is None or DRIVER is None:
    skip("chromium or chromedriver is not installed")

failures = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what)
    if not condition:
        failures.append(what)


def fmt(v):
    """The page's number format (app.js fmt): 4 significant digits, exponent outside [1e-3, 1e5)."""
    if v == 0:
        return "0"
    if abs(v) >= 1e5 or abs(v) < 1e-3:
        mantissa, exponent = f"{v:.3e}".split("e")
        return f"{mantissa}e{'+' if int(exponent) >= 0 else '-'}{abs(int(exponent))}"
    text = f"{float(f'{v:.4g}'):.12g}"
    return text


def run(cmd, **kwargs):
    print("$", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, **kwargs)


def fill_store(armbench, store, out):
    """Three commits of a two-law compare (samples kept) and a 2 x 3 study at the last."""
    for commit in ("c1", "c2", "c3"):
        run([armbench, "--store", store, "--store-samples", "--tag", f"commit={commit}",
             "compare", "--preset", "paper-arm3", "--controllers", "proposed,song_huang",
             "--set", "options.duration=1", "--no-plots", "--no-progress",
             "--out", os.path.join(out, f"compare-{commit}")])
    spec = os.path.join(out, "tiny-study.yaml")
    with open(spec, "w") as f:
        f.write("name: tiny\n"
                "base: {preset: paper-arm3, options: {duration: 0.5}}\n"
                "axes:\n"
                "  - {name: k, paths: ['controller.*.k'], logspace: {start: 10, stop: 1000, count: 3}}\n"
                "variants:\n"
                "  - {label: proposed, controller: {proposed: {}}}\n"
                "  - {label: song_huang, controller: {song_huang: {}}}\n")
    run([armbench, "--store", store, "--tag", "commit=c3", "study", spec, "--no-plots",
         "--no-progress", "--out", os.path.join(out, "study")])
    with open(os.path.join(out, "compare-c3", "summary.json")) as f:
        return json.load(f)


def start(cmd, marker):
    """Starts `cmd` and reads its output up to the line holding `marker` ("http…"): the URL."""
    print("$", " ".join(cmd), flush=True)
    process = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in process.stdout:
        print("  |", line.rstrip())
        if marker in line:
            url = line[line.index("http"):].split()[0]
            return process, url
    process.wait()
    raise RuntimeError(f"{cmd[0]} exited ({process.returncode}) before serving")


def browser(width, height, phone=False):
    """Headless Chromium with a `width` x `height` viewport (a phone's: emulated, since a
    desktop window is at least 500 px wide)."""
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                f"--window-size={width},{height}"):
        options.add_argument(arg)
    if phone:
        options.add_experimental_option("mobileEmulation", {
            "deviceMetrics": {"width": width, "height": height, "pixelRatio": 2.0}})
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(DRIVER), options=options)


def load(driver, url):
    """Opens `url` and waits for the page to say it is drawn (body[data-ready])."""
    driver.get("about:blank")
    driver.get(url)
    WebDriverWait(driver, 60).until(
        lambda d: d.execute_script("return document.body.dataset.ready === 'true'"))


def console_errors(driver):
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def drawn_canvases(driver):
    """Per canvas of the page: how many of its pixels are not transparent."""
    return driver.execute_script("""
        return Array.from(document.querySelectorAll('canvas')).map((c) => {
          const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
          let n = 0;
          for (let i = 3; i < d.length; i += 4) if (d[i] !== 0) ++n;
          return n;
        });""")


def page_checks(driver, name, shots, min_canvases=0):
    errors = driver.find_elements(By.CSS_SELECTOR, ".error")
    check(not errors, f"{name}: no error box" + (f" ({errors[0].text})" if errors else ""))
    pixels = drawn_canvases(driver)
    check(len(pixels) >= min_canvases, f"{name}: {len(pixels)} charts (>= {min_canvases})")
    check(all(n > 0 for n in pixels), f"{name}: every canvas drawn ({pixels})")
    width = driver.execute_script(
        "return [document.documentElement.scrollWidth, window.innerWidth]")
    check(width[0] <= width[1] + 1, f"{name}: no sideways scroll ({width[0]} <= {width[1]})")
    logs = console_errors(driver)
    check(not logs, f"{name}: console free of errors {logs}")
    path = os.path.join(shots, f"{name}.png")
    driver.save_screenshot(path)
    print(f"     screenshot {path}")


def cell_texts(driver, selector):
    return [e.text for e in driver.find_elements(By.CSS_SELECTOR, selector)]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--armbench", required=True)
    parser.add_argument("--server", required=True)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    shutil.rmtree(args.out, ignore_errors=True)
    shots = os.path.join(args.out, "screenshots")
    os.makedirs(shots)
    store = os.path.join(args.out, "results.db")
    summary = fill_store(args.armbench, store, args.out)

    server, url = start([args.server, "--listen", "127.0.0.1:0", "--workers", "1", "--store",
                         store, "--http", "127.0.0.1:0"], "dashboard on ")
    driver = None
    try:
        driver = browser(1280, 800)
        # Leaderboard: the laws' latest runs (commit c3) with the CLI's numbers and best marks.
        load(driver, url + "#/leaderboard?preset=paper-arm3")
        page_checks(driver, "leaderboard", shots)
        body = driver.find_element(By.TAG_NAME, "main").text
        for label in ("proposed", "song_huang"):
            rms = summary["runs"][label]["metrics"]["rms_e"]
            row = [r for r in driver.find_elements(By.CSS_SELECTOR, "tbody tr")
                   if r.find_elements(By.TAG_NAME, "td")[0].text.startswith("rms_e ")]
            texts = [td.text for td in row[0].find_elements(By.TAG_NAME, "td")] if row else []
            check(fmt(rms) in texts, f"leaderboard: {label}'s rms_e {fmt(rms)} in {texts}")
        best_rms = summary["best"]["rms_e"]
        best_cells = [e.text for e in driver.find_elements(
            By.XPATH, "//tr[td[1][starts-with(., 'rms_e ')]]/td[contains(@class, 'best')]")]
        expected_best = [fmt(summary["runs"][label]["metrics"]["rms_e"]) for label in best_rms]
        check(best_cells == expected_best,
              f"leaderboard: rms_e's best cell {best_cells} is the CLI's best {expected_best}")
        check("c3" in body, "leaderboard: the latest runs are commit c3's")

        # Runs: every stored run (3 compares x 2 laws + 6 study runs), filterable.
        load(driver, url + "#/runs")
        page_checks(driver, "runs", shots)
        check(len(driver.find_elements(By.CSS_SELECTOR, "tbody tr")) == 12, "runs: 12 rows")
        load(driver, url + "#/runs?controller=song_huang&tag=commit%3Dc2")
        rows = driver.find_elements(By.CSS_SELECTOR, "tbody tr")
        check(len(rows) == 1, f"runs: one song_huang run of commit c2 ({len(rows)})")

        # Run: the c3 proposed run's metrics and plots; zoom re-queries the samples.
        listing = driver.execute_script(
            "return fetch('/api/runs?controller=proposed&tag=commit%3Dc3&group=')"
            ".then((r) => r.json())")
        run_id = [r["run_id"] for r in listing["runs"] if not r["group"]][0]
        load(driver, url + "#/run/" + run_id)
        page_checks(driver, "run", shots, min_canvases=5)
        metrics = driver.find_element(By.TAG_NAME, "main").text
        rms = summary["runs"]["proposed"]["metrics"]["rms_e"]
        check(fmt(rms) in metrics, f"run: rms_e {fmt(rms)} shown")
        check("preset: paper-arm3" in metrics or "paper-arm3" in metrics, "run: request YAML")
        window = driver.find_element(By.CSS_SELECTOR, ".toolbar .muted")
        before = window.text
        canvas = driver.find_elements(By.TAG_NAME, "canvas")[0]
        ActionChains(driver).move_to_element_with_offset(canvas, -100, 0).click_and_hold() \
            .move_by_offset(120, 0).release().perform()
        WebDriverWait(driver, 30).until(lambda d: window.text != before)
        check(window.text != before, f"run: a drag zooms ({before} -> {window.text})")
        page_checks(driver, "run-zoomed", shots, min_canvases=5)

        # Studies and the study: its grid per variant, three points each.
        load(driver, url + "#/studies")
        page_checks(driver, "studies", shots)
        check("study:tiny" in driver.find_element(By.TAG_NAME, "main").text, "studies: tiny listed")
        load(driver, url + "#/study?group=study%3Atiny")
        page_checks(driver, "study", shots, min_canvases=2)
        text = driver.find_element(By.TAG_NAME, "main").text
        check("6 runs, 2 variants" in text, "study: 6 runs, 2 variants")

        # History: one line per law over the three commits.
        load(driver, url + "#/history?metric=rms_e&preset=paper-arm3")
        page_checks(driver, "history", shots, min_canvases=1)
        commits = cell_texts(driver, "tbody tr td:nth-child(2)")
        check({"c1", "c2", "c3"} <= set(commits), f"history: commits c1, c2, c3 ({set(commits)})")

        # A phone's width.
        driver.quit()
        driver = browser(390, 844, phone=True)
        load(driver, url + "#/leaderboard")
        check(driver.execute_script("return window.innerWidth") == 390, "phone: 390 px wide")
        page_checks(driver, "phone-leaderboard", shots)
        load(driver, url + "#/run/" + run_id)
        page_checks(driver, "phone-run", shots, min_canvases=5)
    finally:
        if driver is not None:
            driver.quit()
        server.terminate()
        server.wait()

    # armbench dashboard: the CLI's own command over the same store.
    cli, cli_url = start([args.armbench, "--store", store, "dashboard", "--http",
                          "127.0.0.1:0"], "armbench dashboard: ")
    driver = None
    try:
        driver = browser(1280, 800)
        load(driver, cli_url + "#/runs")
        check(len(driver.find_elements(By.CSS_SELECTOR, "tbody tr")) == 12,
              "armbench dashboard: the 12 runs")
        page_checks(driver, "cli-runs", shots)
    finally:
        if driver is not None:
            driver.quit()
        cli.terminate()
        cli.wait()

    print(f"screenshots: {shots}")
    if failures:
        print(f"{len(failures)} checks failed")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
