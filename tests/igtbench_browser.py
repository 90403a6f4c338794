"""Headless Chromium for the tests and benchmarks, with the flags it needs as root and offline;
WebGL runs on SwiftShader (the CPU), so the 3-D view renders without a GPU."""

from __future__ import annotations

import tempfile


def chromium_driver(binary: str = "/usr/bin/chromium", chromedriver: str = "/usr/bin/chromedriver",
                    size: tuple[int, int] = (1280, 800)):
    """A selenium WebDriver on Debian's chromium and chromedriver (never a downloaded browser)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = binary
    for flag in ("--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--ignore-gpu-blocklist", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--disable-dev-shm-usage", f"--window-size={size[0]},{size[1]}",
                 f"--user-data-dir={tempfile.mkdtemp(prefix='igtbench-chromium-')}"):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(chromedriver), options=options)
