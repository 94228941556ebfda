#!/usr/bin/python3
"""Page times of the dashboard in headless Chromium, the two pages a user waits for; not a test.

    /usr/bin/python3 bench/dashboard_timing.py --build build [--work DIR] [--repeat 5]

1. The run page of a stored 20 s paper-arm3 run (2,000,000 steps) recorded at 1 kHz, its samples
   kept: the time from navigation start until every chart is drawn (app.js marks it).
2. The leaderboard over 10,000 stored runs (copies of a compare's runs, armbench_dashboard_fill).

Each page is loaded `--repeat` times in a fresh tab (Chart.js cached after the first, as for a
user); the median and the range are printed. The stores are built once under --work and reused.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.support.ui import WebDriverWait


def sh(cmd):
    print("$", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)


def serve(server, store):
    process = subprocess.Popen([server, "--listen", "127.0.0.1:0", "--workers", "1", "--store",
                                store, "--http", "127.0.0.1:0"],
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in process.stdout:
        if "dashboard on " in line:
            return process, line[line.index("http"):].split()[0]
    raise RuntimeError("armbench-server did not serve")


def drawn_ms(driver, url):
    """Milliseconds from navigation start until the page said it is drawn."""
    driver.get("about:blank")
    driver.get(url)
    WebDriverWait(driver, 120).until(
        lambda d: d.execute_script("return document.body.dataset.ready === 'true'"))
    errors = driver.find_elements("css selector", ".error")
    if errors:
        raise RuntimeError(errors[0].text)
    return driver.execute_script(
        "const loaded = performance.getEntriesByName('armbench-samples-loaded');"
        "return [window.armbenchDrawnAt, loaded.length ? loaded[0].startTime : null]")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--build", default="build")
    parser.add_argument("--work", default="out/dashboard-timing")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    armbench = os.path.join(args.build, "client", "armbench")
    server = os.path.join(args.build, "server", "armbench-server")
    fill = os.path.join(args.build, "bench", "armbench_dashboard_fill")
    os.makedirs(args.work, exist_ok=True)
    long_store = os.path.join(args.work, "long-run.db")
    many_store = os.path.join(args.work, "10000-runs.db")
    if not os.path.exists(long_store):
        sh([armbench, "--store", long_store, "--store-samples", "run", "--preset", "paper-arm3",
            "--sample-rate", "1000", "--no-plots", "--no-progress",
            "--out", os.path.join(args.work, "long-run")])
    if not os.path.exists(many_store):
        templates = os.path.join(args.work, "templates.db")
        sh([armbench, "--store", templates, "compare", "--preset", "paper-arm3", "--controllers",
            "proposed,proposed_known,song_huang", "--set", "options.duration=1", "--no-plots",
            "--no-progress", "--out", os.path.join(args.work, "templates")])
        sh([fill, templates, many_store, "10000"])

    options = webdriver.ChromeOptions()
    options.binary_location = "/usr/bin/chromium"
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1280,800"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    try:
        for name, store, page in (("run page, 20 s paper-arm3 at 1 kHz", long_store, "run"),
                                  ("leaderboard, 10,000 runs", many_store, "leaderboard")):
            process, url = serve(server, store)
            try:
                if page == "run":
                    driver.get(url + "api/runs")
                    listing = json.loads(driver.find_element("tag name", "body").text)
                    target = url + "#/run/" + listing["runs"][0]["run_id"]
                else:
                    target = url + "#/leaderboard"
                loads = [drawn_ms(driver, target) for _ in range(args.repeat)]
                times = [drawn for drawn, _ in loads]
                line = (f"{name}: drawn after median {statistics.median(times):.0f} ms "
                        f"(min {min(times):.0f}, max {max(times):.0f}, {len(times)} loads)")
                if loads[0][1] is not None:
                    fetched = statistics.median(loaded for _, loaded in loads)
                    line += f"; its samples fetched after median {fetched:.0f} ms"
                print(line)
            finally:
                process.terminate()
                process.wait()
    finally:
        driver.quit()
    return 0


if __name__ == "__main__":
    sys.exit(main())
